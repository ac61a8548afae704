# What is wrong: the obstacle's outline crosses itself (a bow tie).
name: Bow tie
grid: {cols: 20, rows: 15, cell: 0.2}
room:
  obstacles:
    - name: bow tie
      polygon: [[10, 5], [14, 9], [14, 5], [10, 9]]  # <- problem
