# machtex_synth: synthetic capture of the built-in scenes (geometry/facade.h): photographs and
# ground-truth frames rendered from the true geometry with Embree.
add_library(machtex_synth
  capture.cpp
)
add_library(machtex::synth ALIAS machtex_synth)
target_link_libraries(machtex_synth PUBLIC machtex_geometry machtex_runtime machtex_runtime_io)
