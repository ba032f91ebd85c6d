\ A small MIQP in CPLEX LP format: two binaries and one continuous variable.
\ Optimum: b1 = 0, b2 = 1, x = -0.5, objective -2.25 (enumerate the three feasible b).
Minimize
 obj: - 3 b1 - 2 b2 + x + [ 2 x ^2 ] / 2
Subject To
 pick: b1 + b2 <= 1
 link: x - 4 b1 >= -1
Bounds
 -5 <= x <= 5
Binaries
 b1 b2
End
