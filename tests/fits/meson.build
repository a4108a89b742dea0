# tests/fits: the committed energy-compensation tables (runtime/src/lobes/
# energy.h) against a small fresh run of tools/fit's independent simulation,
# and the lookups' range, Kulla-Conty furnace and Favg properties. Suite
# 'fits'; MTL_STAT_SCALE scales its sample counts (0.05 under the sanitizers).
test_fits_exe = executable('test_fits', 'test_fits.c', fit_sim_src, trap_src,
  include_directories : [inc_tests, inc_fit],
  c_args : common_defines,
  dependencies : [mtl_runtime_dep, mtl_reference_dep])
test('test_fits', test_fits_exe, suite : 'fits', timeout : 300)
