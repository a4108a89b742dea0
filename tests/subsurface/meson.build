# Subsurface (issue 8): the BSSRDF of mtl/bssrdf.h. Suite 'subsurface'.
# MTL_STAT_SCALE scales the sample counts as in tests/statistical.
sss_test_deps = [mtl_runtime_dep, stat_core_dep]
# The random numbers and the flat medium of mtl_sss (tools/sss/sss_util.c).
sss_util_src = files('../../tools/sss/sss_util.c')
inc_sss = include_directories('../../tools/sss')
foreach t : ['test_sss_profiles', 'test_sss_robust']
  test(t,
    executable(t, t + '.c', sss_util_src,
      include_directories : [inc_tests, inc_runtime, inc_sss],
      c_args : common_defines,
      dependencies : sss_test_deps),
    suite : 'subsurface', timeout : 300)
endforeach
# The walk: the round trip in six shards (two cores), the other parts in them.
test_sss_walk = executable('test_sss_walk', 'test_sss_walk.c', sss_util_src,
  include_directories : [inc_tests, inc_runtime, inc_sss],
  c_args : common_defines,
  dependencies : sss_test_deps)
foreach k : ['1', '2', '3', '4', '5', '6']
  test('test_sss_walk-' + k + 'of6', test_sss_walk, args : [k + '/6'],
    suite : 'subsurface', timeout : 300)
endforeach
