minimise
 obj: [ 4 a ^2 + 2 a * b + 2 b ^2 ] + a - b
st
 r1: a + b > 1
 r2: a - b < 3
 r3:
  a
  + 2 b
  >= -1
bounds
 -1 <= a <= 1
 b <= +inf
binary
 c
end
