\ maximize with generals that are binary, free and infinite bounds, two-sided bounds
Maximize
 value: 3 x + 2 y - z + [ x * y - 2 y ^ 2 - z^2 ] / 2 + 4
Subject To
 c1: x + y + z <= 10
 c2: x - y >= -2
 c3: - x + 2 z = 1
 c4: 2 g1 + 3 g2 =< 4
 c5: x + 1e-3 g1 => -infinity
Bounds
 x free
 -inf <= y <= 5
 z >= -3
 0 <= g1 <= 1
 g2 = 1
Generals
 g1 g2
End
