test('lowering', executable('test_lower', 'test_lower.c',
    include_directories : inc_tests, dependencies : [mtl_compiler_dep, m_dep],
    c_args : common_defines),
  suite : 'compiler')
# Pattern programs: varying stacks against constant ones, empty programs,
# CSE, dead and inactive slots, ranges, errors.
test('pattern_lowering', executable('test_pattern_lower', 'test_pattern_lower.c',
    include_directories : inc_tests, dependencies : [mtl_compiler_dep, m_dep],
    c_args : common_defines),
  suite : 'compiler')
# texture(): images written by the test through the image module (an internal
# header of the runtime), the block's texture table, compile-time errors.
test('texture_lowering', executable('test_texture_lower', 'test_texture_lower.c',
    include_directories : [inc_tests, include_directories('../../runtime/src/preview')],
    dependencies : [mtl_compiler_dep, m_dep],
    c_args : common_defines + ['-D_XOPEN_SOURCE=700']),
  suite : 'compiler', timeout : 120)
