# mtl_fit: simulates and fits the energy-compensation tables of
# runtime/src/lobes/energy.h and writes runtime/src/lobes/energy_tables.c
# (README.md here). Its simulation (fit_sim.c) shares no code with the lobes;
# it uses only the grid maps and interpolation of energy.h. tests/fits
# compiles fit_sim.c as its reference.
fit_sim_src = files('fit_sim.c')
inc_fit = include_directories('.', '../../runtime/src/lobes')
mtl_fit = executable('mtl_fit',
  files('fit_main.c', 'fit_jobs.c', 'fit_check.c', 'fit_write.c', 'fit_pool.c'), fit_sim_src,
  include_directories : [inc_fit, inc_runtime],
  c_args : common_defines,
  dependencies : [m_dep, thread_dep])
# mtl_fit_trap: the trapped-light table energy_trap_table.c (trap.h).
trap_src = files('trap.c')
# Its compensated base reads the committed ms tables (energy_tables.c), the
# runtime's own model of specularEnergyCompensation.
mtl_fit_trap = executable('mtl_fit_trap', files('trap_main.c', 'fit_pool.c'), trap_src, fit_sim_src,
  files('../../runtime/src/lobes/energy_tables.c'),
  include_directories : [inc_fit, inc_runtime],
  c_args : common_defines,
  dependencies : [m_dep, thread_dep])
