# What is wrong: three problems at once; all of them are listed.
name: Several problems
grid: {cols: 20, rows: 15, cell: 0.2}
sensor:
  fov: 0  # <- problem
model:
  omega: thirty  # <- problem
robot:
  scans: [{start: [40, 4], heading: 0}]  # <- problem
