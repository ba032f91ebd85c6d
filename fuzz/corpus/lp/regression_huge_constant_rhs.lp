minimise
 obj: [ 4 a ^2 + 2 a * b + 2 b ^2 ] + a - b
st
 r1: a + b > 1
 rr3:
 8182 dp_1__0 + 0.181= 13.74242524242422
Subject To
 c1: x + y + z <= 10
 c2: x - generalsy >= -2
 c3:99999999999999999999999999999999999999999999999999999999999999999999999999999999999999999999 - x + 2 z = 1
 c4: 2 g1 + 3 g2 =< 4
 c5: x + 1e-3 g1 => -infinity
Bounds
 x free
 -inf <= y <= 5
 z >= -3
 0 <=  c
end
