# needlesteer_report: the PDF report of a session (QPdfWriter, QPainter, QImage). Qt Gui only: no
# widgets, no VTK, no X11 of its own, so the command-line tool can link it. The 3D view is an
# image handed in (ui/report_snapshot renders it with VTK in the widget library).
find_package(Qt6 6.4 REQUIRED COMPONENTS Gui)
add_library(needlesteer_report STATIC
  layout.hpp layout.cpp
  data.hpp data.cpp
  config_table.hpp config_table.cpp
  pages.hpp cover_pages.cpp pass_pages.cpp tables.cpp
  writer.hpp writer.cpp)
target_link_libraries(needlesteer_report
  PUBLIC needlesteer_core Qt6::Gui
  PRIVATE needlesteer_warnings)
needlesteer_layer(needlesteer_report LAYER ui)
