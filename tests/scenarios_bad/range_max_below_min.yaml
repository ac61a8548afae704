# What is wrong: the sensor's range_max is smaller than its range_min.
name: Inverted ranges
grid: {cols: 20, rows: 15, cell: 0.2}
sensor:
  range_min: 0.5
  range_max: 0.3  # <- problem
