# Runtime tests: schema table, block record and file form, JSON form, colour.
# test_bsdf_wo_cache: mtl_bsdf_set_wo changes no result of the public BSDF calls.
# test_pattern: the pattern VM, programs in the file form, set-up of a block with one.
foreach t : ['test_schema', 'test_block', 'test_json', 'test_color', 'test_bsdf_wo_cache',
    'test_pattern', 'test_hair_block']
  exe = executable(t, t + '.c',
    include_directories : inc_tests,
    c_args : common_defines,
    dependencies : [mtl_runtime_dep])
  test(t, exe, suite : 'runtime', timeout : 120)
endforeach

# Lobe tests: they call the internal lobe functions of runtime/src/lobes/lobe.h.
test_lobes_basic_exe = executable('test_lobes_basic', 'test_lobes_basic.c',
  include_directories : [inc_tests, include_directories('../../runtime/src/lobes')],
  c_args : common_defines,
  dependencies : [mtl_runtime_dep])
test('test_lobes_basic', test_lobes_basic_exe, suite : 'runtime', timeout : 120)

# libFuzzer target for the block reader (-Dfuzzers=true, clang only). The block
# sources are compiled in, so that the fuzzer sees their coverage.
if get_option('fuzzers') and cc.get_id() == 'clang'
  executable('fuzz_block_decode', 'fuzz_block_decode.c',
    files('../../runtime/src/error.c', '../../runtime/src/schema.c', '../../runtime/src/suggest.c',
          '../../runtime/src/block.c', '../../runtime/src/block_io.c',
          '../../runtime/src/block_program.c',
          '../../runtime/src/block_json.c'),
    include_directories : inc_runtime,
    c_args : ['-fsanitize=fuzzer'],
    link_args : ['-fsanitize=fuzzer'],
    dependencies : [zlib_dep, m_dep])
endif

# Microfacet core, Fresnel, specular and glass lobes, through the internal
# lobe contract (runtime/src/lobes/lobe.h).
foreach t : ['test_microfacet', 'test_specular_glass', 'test_fresnel_table']
  exe = executable(t, t + '.c',
    include_directories : [inc_tests, include_directories('../../runtime/src/lobes')],
    c_args : common_defines,
    dependencies : [mtl_runtime_dep])
  test(t, exe, suite : 'runtime', timeout : 120)
endforeach

# The direction table (mtl_bsdf_options.tabulate) against the exact terms,
# for every standard material and the McQueen stack.
test('test_bsdf_table',
  executable('test_bsdf_table', 'test_bsdf_table.c',
    include_directories : inc_tests,
    c_args : common_defines,
    dependencies : [mtl_compiler_dep]),
  suite : 'runtime', timeout : 120)
