# What is wrong: with 1 mm cells the safety distance (3 cells = 3 mm) is nearer than
# the nearest reading the sensor accepts (range_min 9.45 mm): no echo could stop it.
name: Model railway
grid: {cols: 40, rows: 30, cell: 0.001}
robot:
  safety: 3  # <- problem
  scans: [{start: [10, 10], heading: 0}]
