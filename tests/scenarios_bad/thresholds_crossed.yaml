# What is wrong: the hysteresis's empty threshold t_e is above the occupied one t_o.
name: Crossed thresholds
grid: {cols: 20, rows: 15, cell: 0.2}
model:
  t_o: 0.25
  t_e: 0.5  # <- problem
