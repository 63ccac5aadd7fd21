#include "ui/main_window.hpp"

#include <QLabel>

namespace ns::ui {

MainWindow::MainWindow(QWidget* parent) : QMainWindow(parent)
{
    setWindowTitle(tr("NeedleSteer console"));
    setCentralWidget(new QLabel(tr("NeedleSteer"), this));
}

} // namespace ns::ui
