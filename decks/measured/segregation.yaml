# Sand fractions of the truncated mixture heap (paper section "Segregation Ratio"), by DIP.
source: Wang, Deng, Taheri, section "Segregation Ratio"
measured:   # DIP of the photograph of the experimental heap
  sand_fraction_inner: {value: 0.6986, uncertainty: 0.02, basis: "paper text; uncertainty assumed (DIP of one heap, not stated)"}
  sand_fraction_outer: {value: 0.3209, uncertainty: 0.02, basis: "paper text; uncertainty assumed (DIP of one heap, not stated)"}
simulated:  # DIP of the rendering of the paper's PFC3D heap
  sand_fraction_inner: {value: 0.6600, uncertainty: 0.02, basis: "paper text; uncertainty assumed (one heap)"}
  sand_fraction_outer: {value: 0.3909, uncertainty: 0.02, basis: "paper text; uncertainty assumed (one heap)"}
