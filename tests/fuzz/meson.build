# Fuzz targets (docs/robustness.md): the lexer and parser, the whole compiler,
# and the pattern VM with the BSDF it feeds; tests/runtime/fuzz_block_decode.c
# is the block reader's. Every target is built in every build with replay.c
# as its main and replays its seed and regression corpora as an ordinary test
# (suite 'fuzz'); with -Dfuzzers=true and clang, each is also built as a
# libFuzzer executable (tests/fuzz/run_fuzzers.sh runs them for a bounded time).
fuzz_root = meson.project_source_root()
fuzz_seed_text = [fuzz_root / 'tests/good', fuzz_root / 'tests/bad', fuzz_root / 'examples',
                  fuzz_root / 'stdlib_materials']
fuzz_targets = {
  'fuzz_parse' : [files('fuzz_parse.c'), [mtl_lang_dep],
                  fuzz_seed_text + [meson.current_source_dir() / 'regress/parse']],
  'fuzz_compile' : [files('fuzz_compile.c'), [mtl_compiler_dep],
                    fuzz_seed_text + [meson.current_source_dir() / 'regress/compile']],
  'fuzz_pattern' : [files('fuzz_pattern.c'), [mtl_runtime_dep, zlib_dep],
                    [meson.current_source_dir() / 'regress/pattern']],
  'fuzz_block_decode' : [files('../runtime/fuzz_block_decode.c'), [mtl_runtime_dep, zlib_dep],
                         [meson.current_source_dir() / 'regress/block_decode']],
}
foreach name, t : fuzz_targets
  replay = executable(name + '_replay', t[0], 'replay.c',
    c_args : common_defines,
    dependencies : t[1])
  test(name + '_replay', replay, args : t[2], suite : 'fuzz', timeout : 300)
  if get_option('fuzzers') and cc.get_id() == 'clang' and name != 'fuzz_block_decode'
    executable(name, t[0],
      c_args : common_defines + ['-fsanitize=fuzzer'],
      link_args : ['-fsanitize=fuzzer'],
      dependencies : t[1])
  endif
endforeach
