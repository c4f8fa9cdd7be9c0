# Bead drop measurements (paper section "Damping Ratio", Figure 4). Only the means are in the
# text; the per-drop values are in Figure 4, which the text does not include (none invented here).
# Every value carries a standard uncertainty; "basis" says where it comes from.
source: Wang, Deng, Taheri, "Digital image processing on segregation of rubber sand mixture", section "Damping Ratio"
drop_height_mm: {value: 340.0, uncertainty: 1.0, basis: "assumed, release height read on the scale board"}
bead_radius_mm: {value: 5.0, uncertainty: 0.05, basis: "assumed, bead tolerance"}
beads:
  silica:
    n_beads: 4
    drops_per_bead: 3
    rebound_mm:
      value: 170.0
      # The paper states a standard deviation of 0.3 without a unit; read as mm per drop. The
      # uncertainty of the mean adds a reading uncertainty of the 60 fps video on the scale board.
      sd_per_drop: 0.3
      reading_uncertainty: 1.0
      basis: paper mean of 12 drops; sd unit assumed mm; reading uncertainty assumed
    # Values the paper states, with their rounding as uncertainty; the workflow checks them.
    alpha_stated: {value: 0.49, uncertainty: 0.005, basis: "paper text, rounding"}
    zeta_text: {value: 0.22, uncertainty: 0.005, basis: "paper text, rounding"}
    zeta_table1: {value: 0.63, uncertainty: 0.005, basis: "paper Table 1, rounding"}
  rubber:
    n_beads: 4
    drops_per_bead: 3
    rebound_mm:
      value: 31.9
      sd_per_drop: 0.16
      reading_uncertainty: 1.0
      basis: paper mean of 12 drops; sd unit assumed mm; reading uncertainty assumed
    alpha_stated: {value: 0.078, uncertainty: 0.0005, basis: "paper text, rounding"}
    zeta_text: {value: 0.63, uncertainty: 0.005, basis: "paper text, rounding"}
    zeta_table1: {value: 0.22, uncertainty: 0.005, basis: "paper Table 1, rounding"}
