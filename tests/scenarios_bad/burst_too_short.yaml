# What is wrong: a burst of 1 microsecond is shorter than one cycle of the 40 kHz
# wave (25 microseconds): nothing would be emitted.
name: Blip
grid: {cols: 20, rows: 15, cell: 0.2}
sensor:
  burst: 1.0e-6  # <- problem
robot:
  scans: [{start: [4, 4], heading: 0}]
