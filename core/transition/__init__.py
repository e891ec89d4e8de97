"""Transitions between clips (thesis chapter 5).

distance   Kovar & Gleicher's point-cloud distance (eq. 5.1) and the aligning transform
features   heading and the cheap pose features of the k-d tree prefilter
mirror     the left/right mirror of a clip (doubles what a database can offer)
database   clips grouped by skeleton, their positions, contacts and features, cached on disk
search     the pieces C whose start is like A's end and whose end is like B's start
match      the grid of A's out-points against B's in-points and its minima: cut points
blend      direct, searched and foot-alternating joins, keeping A and B exact
graph      the motion graph over support-point segments (thesis 5.2)
inbetween  filling the placeholder frames of in-betweening windows (the batch interface)
metrics    L2Q, L2P, NPSS and foot skate of generated frames (the in-betweening benchmark)
"""
