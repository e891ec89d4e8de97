"""Seam's core: motion data, file formats, kinematics, codecs. numpy/scipy only."""
