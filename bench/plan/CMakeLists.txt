# The acceptance check of `starcal plan` (docs/planning.md): prediction against >= 20 noise draws.
add_executable(plan_monte_carlo plan_monte_carlo.cc)
target_link_libraries(plan_monte_carlo PRIVATE starcal_plan fmt::fmt)
