# Project tools that are not part of the runtime: the energy-compensation
# fitter (fit/) and the accuracy-against-cost study (study/).
subdir('fit')
subdir('study')
subdir('sss')
