# Project tools that are not part of the runtime: the energy-compensation
# fitter (fit/), the accuracy-against-cost study (study/), the subsurface
# tool (sss/) and the hair volume-colour fit (hair/).
subdir('fit')
subdir('study')
subdir('sss')
subdir('hair')
