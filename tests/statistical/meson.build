# The statistical verifier of the BSDF (README.md here): chi-square of sample
# against pdf, sample/eval/pdf consistency, white furnace, reciprocity and
# stability, through the public API. Suite 'statistical'. MTL_STAT_SCALE
# (tests/run.sh: 0.05 for the sanitizer build) scales the sample counts.
# Heavy tests are split into shards ("K/N" argument) so that two cores share
# them; every shard counts the tests of all shards in its Sidak correction.

# The numerical tools (random numbers, sphere grid, cubature, chi-square):
# no BSDF, so the self-test needs nothing else.
stat_core = static_library('mtl_stat_core',
  files('stat_util.c', 'stat_quad.c', 'stat_chi2.c'),
  include_directories : [inc_tests, inc_runtime],
  c_args : common_defines)
stat_core_dep = declare_dependency(link_with : stat_core,
  include_directories : include_directories('.'),
  dependencies : [m_dep])

# The test grid: blocks through mtl_block_set_param, stdlib materials through
# the compiler.
stat_cases = static_library('mtl_stat_cases', files('stat_cases.c'),
  include_directories : inc_tests,
  c_args : common_defines,
  dependencies : [mtl_compiler_dep])
stat_dep = declare_dependency(link_with : stat_cases,
  dependencies : [stat_core_dep, mtl_compiler_dep])

test('stat-selftest',
  executable('stat_selftest', 'test_selftest.c',
    include_directories : [inc_tests, inc_runtime],
    c_args : common_defines, dependencies : [stat_core_dep]),
  suite : 'statistical', timeout : 120)

stat_chi2 = executable('stat_chi2', 'test_chi2.c',
  c_args : common_defines, dependencies : [stat_dep])
foreach k : ['1', '2', '3', '4']
  test('stat-chi2-' + k + 'of4', stat_chi2, args : [k + '/4'],
    suite : 'statistical', timeout : 900, priority : 20)
endforeach

stat_furnace = executable('stat_furnace', 'test_furnace.c',
  c_args : common_defines, dependencies : [stat_dep])
foreach k : ['1', '2']
  test('stat-furnace-' + k + 'of2', stat_furnace, args : [k + '/2'],
    suite : 'statistical', timeout : 900, priority : 10)
endforeach

stat_by_name = {'chi2' : stat_chi2, 'furnace' : stat_furnace}
foreach t : ['consistency', 'reciprocity']
  exe = executable('stat_' + t, 'test_' + t + '.c',
      c_args : common_defines, dependencies : [stat_dep])
  stat_by_name += {t : exe}
  test('stat-' + t, exe, suite : 'statistical', timeout : 900, priority : 5)
endforeach

# The same verdicts on the standard materials set up with their direction
# table (mtl_bsdf_options.tabulate: the interpolated mixture terms).
foreach t : ['chi2', 'furnace', 'consistency', 'reciprocity']
  test('stat-' + t + '-tabulated', stat_by_name[t],
    env : ['MTL_STAT_TABULATE=1', 'MTL_STAT_FILTER=material'],
    suite : 'statistical', timeout : 900, priority : 5)
endforeach

# Stability: two executables (random parameter boxes; the grid and the stdlib
# under hostile injection), 5e6 calls each at full scale.
foreach part : [['a', '0'], ['b', '1']]
  test('stat-stability-' + part[0],
    executable('stat_stability_' + part[0], 'test_stability.c',
      c_args : common_defines + ['-DSTAB_PART=' + part[1]],
      dependencies : [stat_dep]),
    suite : 'statistical', timeout : 900, priority : 5)
endforeach
