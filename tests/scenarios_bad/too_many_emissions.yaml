# What is wrong: a day of simulated time with an emission every millisecond is 86.4
# million emissions, far more than a run may fire (kit.scenario.MAX_EMISSIONS).
name: Endless pinging
grid: {cols: 20, rows: 15, cell: 0.02}
sensor: {range_max: 0.15, period: 0.001, burst: 0.0005}
robot:
  max_time: 86400  # <- problem
  scans: [{start: [4, 4], heading: 0}]
