# Small C programs that use only the public API.
batch_compile_exe = executable('batch_compile', 'batch_compile.c',
  dependencies : [mtl_compiler_dep])
# Set up a block's BSDF at a shading point and sample a few directions.
bsdf_probe_exe = executable('bsdf_probe', 'bsdf_probe.c',
  dependencies : [mtl_compiler_dep])
# The hair albedo test grid of the course notes' Figure 14 (examples/hair_grid.sh).
hair_grid_exe = executable('hair_grid', 'hair_grid.c',
  dependencies : [mtl_compiler_dep])
