# What is wrong: an echo from 8 m takes 47 ms to come back, but the sensor fires every
# 10 ms: the next emission would fire before the echo is back.
name: Impatient sensor
grid: {cols: 20, rows: 15, cell: 0.2}
sensor:
  range_max: 8.0
  period: 0.01  # <- problem
  burst: 0.001
robot:
  scans: [{start: [4, 4], heading: 0}]
