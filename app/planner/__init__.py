"""Planning core: grid, shortest paths, energy, feasibility, OR-Tools allocation, routes, validator."""
