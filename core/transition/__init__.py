"""Transitions between clips (thesis chapter 5).

distance   Kovar & Gleicher's point-cloud distance (eq. 5.1) and the aligning transform
features   heading and the cheap pose features of the k-d tree prefilter
mirror     the left/right mirror of a clip (doubles what a database can offer)
database   clips grouped by skeleton, their positions, contacts and features, cached on disk
search     the pieces C whose start is like A's end and whose end is like B's start
match      the grid of A's out-points against B's in-points and its minima: cut points
blend      joining A's end to B's start, keeping A and B exact: the overview, and the old names
ends       stage 1 of a join: the legs, ground levels and planted feet at A's end and B's start
placement  stage 2: where B goes (one yaw and ground translation)
seams      stage 3: how the seams' offsets are spread (Seams, seam lengths, ramps, decays)
piece      stage 4: the transition's frames (direct interpolation, or pieces bent and averaged)
feet       stage 5: the leg schedule of foot alternation, and the lock holding planted feet
assembly   stage 6: A + transition + B as one clip, and the Join record
join       the modes, direct, search and graph, running the stages in order
graph      the motion graph over support-point segments (thesis 5.2)
make       one transition of a sequence: pieces found or not, joined, or joined directly
inbetween  filling the placeholder frames of in-betweening windows (the batch interface)
metrics    L2Q, L2P, NPSS and foot skate of generated frames (the in-betweening benchmark)
"""
