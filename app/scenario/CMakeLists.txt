# needlesteer_scenario: the scripted operators (the paper's scenarios, the console's --script) and
# the runner that drives one on the simulated stack. No Qt.
add_library(needlesteer_scenario STATIC
  scenario.cpp
  paper_scenarios.cpp
  image_guided.cpp
  console_script.cpp
  scenario_run.cpp)
target_link_libraries(needlesteer_scenario PUBLIC needlesteer_hardware PRIVATE needlesteer_warnings)
needlesteer_layer(needlesteer_scenario LAYER app)
