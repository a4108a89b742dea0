# Hair (issue 9): the fibre model of mtl/hair.h. Suite 'hair'.
# MTL_STAT_SCALE scales the sample counts as in tests/statistical; the
# furnace quadrature is split into shards ("K/N") so that two cores share it.
hair_test_deps = [mtl_runtime_dep, stat_core_dep]
test_hair_furnace = executable('test_hair_furnace', 'test_hair_furnace.c',
  include_directories : [inc_tests, inc_runtime],
  c_args : common_defines,
  dependencies : hair_test_deps)
foreach k : ['1', '2', '3']
  test('test_hair_furnace-' + k + 'of3', test_hair_furnace, args : [k + '/3'],
    suite : 'hair', timeout : 300)
endforeach
test_hair_chi2 = executable('test_hair_chi2', 'test_hair_chi2.c',
  include_directories : [inc_tests, inc_runtime],
  c_args : common_defines,
  dependencies : hair_test_deps)
foreach k : ['1', '2', '3']
  test('test_hair_chi2-' + k + 'of3', test_hair_chi2, args : [k + '/3'],
    suite : 'hair', timeout : 300)
endforeach
# Stability, reciprocity (they reach the internal residual densities and Mp)
# and the inversions.
foreach t : ['test_hair_robust', 'test_hair_invert']
  test(t,
    executable(t, t + '.c',
      include_directories : [inc_tests, inc_runtime],
      c_args : common_defines,
      dependencies : hair_test_deps),
    suite : 'hair', timeout : 300)
endforeach
# The volume-colour inversion against a fresh simulation of the volume it was
# fitted to (tools/hair/hair_volume.c).
test('test_hair_volume',
  executable('test_hair_volume', 'test_hair_volume.c', hair_volume_src,
    include_directories : [inc_tests, inc_runtime, inc_hair_tool],
    c_args : common_defines,
    dependencies : hair_test_deps),
  suite : 'hair', timeout : 300)
# The volume-colour inversion of hairColorSource volume against a fresh render
# of the preview's groom it was fitted to (tools/hair/groom.c).
test('test_hair_groom',
  executable('test_hair_groom', 'test_hair_groom.c', hair_groom_src,
    include_directories : [inc_tests, inc_runtime, inc_hair_tool],
    c_args : common_defines,
    dependencies : hair_test_deps + [thread_dep]),
  suite : 'hair', timeout : 300)
