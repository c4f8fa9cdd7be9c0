# Segregation study: the repose study's mixture heap truncated at mid height (paper sections
# "Segregation Observation", "Digital Image Processing", "Segregation Ratio", Eq. 3-5, Figures 8-14).
case: mixture              # a case of decks/repose.yaml (its heaps are shared with the repose study)
sand_material: sand        # the ingredient whose fraction is reported (material A of Eq. 5)
cut_fraction: 0.5          # the top cone is removed at this fraction of the apex height
dip:
  threshold: 0.35          # the paper's grey-level threshold (Eq. 4), or "otsu"
  background: blue         # blue: the paper's blue channel > 245; hue: a blue hue range
render_size: 1000          # px, square renderings
