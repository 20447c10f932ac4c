# a scenario with vehicle overrides: merging them over config/vehicle.yaml once read a YAML handle
# through a dangling reference
vehicle:
  cavity:
    radius_factor: 1.2
