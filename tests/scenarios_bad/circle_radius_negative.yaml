# What is wrong: a circle of negative radius.
name: Negative radius
grid: {cols: 20, rows: 15, cell: 0.2}
room:
  obstacles:
    - circle:
        center: [10, 7]
        radius: -1  # <- problem
