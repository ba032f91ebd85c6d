\ a sparse-form chain: states defined by equality rows (presolve aggregates them)
Minimize
 obj: 0.5 u0 - d + [ 2 x1 ^2 + 2 x2 ^2 + 2 x2 * u1 ] / 2
Subject To
 dyn1: x1 - u0 = 0.25
 dyn2: x2 - 0.5 x1 - u1 = 0
 dyn3: x3 - 0.8 x2 - u2 = 0.1
 bigm: x2 + 3 d <= 3
 bigm2: - x3 + 2 d <= 1.5
Bounds
 -100 <= x1 <= 100
 -1 <= x2 <= 1
 x3 free
 -1 <= u0 <= 1
 -1 <= u1 <= 1
 -1 <= u2 <= 1
Binaries
 d
End
