# machtex_eval: the Mach band metric and the other figures, the evaluation harness (a path
# played against ground truth), leave-one-out evaluation, the cross-fade study, plots and the demo.
add_library(machtex_eval
  crossfade.cpp
  demo.cpp
  eval.cpp
  experiment.cpp
  metrics.cpp
  plot.cpp
)
add_library(machtex::eval ALIAS machtex_eval)
target_link_libraries(machtex_eval
  PUBLIC machtex_bake machtex_synth machtex_runtime
  PRIVATE nlohmann_json::nlohmann_json TBB::tbb)
