\ Two periods of uncapacitated lot sizing, as SCIP writes it: production x, stock s
\ (both in [0, inf) by the format's default), set-ups y. Optimum 675 (y0 = 1, x0 = 122).
Minimize
 Obj: +120 y0 +348 y1 +3 s0 +2 s1 +3 x0 +4 x1
Subject to
 bal0: +1 x0 -1 s0 = +59
 su0: +1 x0 -122 y0 <= +0
 bal1: +1 s0 +1 x1 -1 s1 = +63
 su1: +1 x1 -122 y1 <= +0
Bounds
 0 <= y0 <= 1
 0 <= y1 <= 1
Binaries
 y0 y1
End
