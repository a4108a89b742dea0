# Benchmarks: executables that print numbers, not tests. Run them by hand,
# e.g. `build/tests/bench/bench_compile`, or all with `meson test --benchmark`.
bench_compile = executable('bench_compile', files('compile_bench.c'),
  c_args : common_defines,
  dependencies : [mtl_compiler_dep],
  build_by_default : true,
  install : false)
benchmark('compile', bench_compile, timeout : 1200)

# The preview renderer: camera samples per second, 1 and 2 threads.
bench_preview = executable('bench_preview', files('preview_bench.c'),
  c_args : common_defines,
  dependencies : [mtl_compiler_dep],
  build_by_default : true,
  install : false)
benchmark('preview', bench_preview, timeout : 1200)

# The lobe functions alone (local frame) against the same lobe through the
# public API: the dispatcher's share of an eval.
bench_lobes = executable('bench_lobes', files('lobe_bench.c'),
  c_args : common_defines,
  include_directories : include_directories('../../runtime/src'),
  dependencies : [mtl_compiler_dep],
  build_by_default : true,
  install : false)
benchmark('lobes', bench_lobes, timeout : 600)

# A textured block's pattern program and set-up per shading point, in wall
# and thread CPU time (a fair comparison on a shared machine):
#   build/tests/bench/bench_pattern examples/mcqueen.mtl
bench_pattern = executable('bench_pattern', files('pattern_bench.c'),
  c_args : common_defines,
  dependencies : [mtl_compiler_dep],
  build_by_default : true,
  install : false)

# A hash of every bit eval, sample and pdf return, per block and set-up: a
# change meant to change no result prints the same lines before and after.
#   build/tests/bench/bsdf_hash BLOCK.mtlb ...
executable('bsdf_hash', files('bsdf_hash.c'),
  c_args : common_defines,
  dependencies : [mtl_compiler_dep],
  build_by_default : true,
  install : false)
