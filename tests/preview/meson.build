# Preview tests: the OIIO image shim and the environment light.
inc_preview = include_directories('../../runtime/src/preview')
foreach t : ['test_image_io', 'test_envmap']
  exe = executable(t, t + '.c',
    include_directories : [inc_tests, inc_preview],
    c_args : common_defines,
    dependencies : [mtl_runtime_dep])
  test(t, exe, suite : 'preview', timeout : 120)
endforeach
