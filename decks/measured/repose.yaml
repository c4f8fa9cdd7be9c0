# Measured angles of repose (paper section "Angle of Repose", Table 2). Table 2 itself is missing
# from the paper's text: only the sand value is stated (31.1 deg measured, 31.4 simulated). Rubber
# and mixture values are unknown: they are left out, never invented; their cases report no
# measured angle until a user adds one.
source: Wang, Deng, Taheri, section "Angle of Repose"
# operator: how the value was read. The experiment "recorded the height and diameter at two
# directions", i.e. atan(2H/D): the laboratory operator (post.repose.ruler_reading). The rolling
# friction is calibrated against the simulated heaps read by the same operator.
angles_deg:
  sand: {value: 31.1, uncertainty: 1.0, operator: lab, basis: "paper text, 3 repetitions; uncertainty assumed (not stated)"}
