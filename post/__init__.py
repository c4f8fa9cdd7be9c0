"""DEM calibration and validation workflow for granular mixtures: post-processing package."""
