\ a comment line
\Problem name: demo
MAXIMIZE
 profit: 3 x + 2y
   - 0.5 z + [ - x ^2 - 2 x * y
   - y ^ 2 ] / 2 + 7      \ constant last
such that
 c1: x + y =< 4
 c2: x - y => -2
  -z + x = 0.5
 R4: 2 d1 + d2 >= 1
bounds
 -inf <= x <= 3
 y >= -1
 y <= 1e30
 z free
 0 <= g <= 1
Binary
 d1 d2
General
 g
end
