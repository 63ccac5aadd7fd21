#pragma once
// The console's main window.
#include <QMainWindow>

namespace ns::ui {

class MainWindow : public QMainWindow {
    Q_OBJECT
public:
    explicit MainWindow(QWidget* parent = nullptr);
};

} // namespace ns::ui
