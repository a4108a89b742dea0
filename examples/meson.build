# Small C programs that use only the public API.
batch_compile_exe = executable('batch_compile', 'batch_compile.c',
  dependencies : [mtl_compiler_dep])
