// needlesteer-console: the GUI entry point.
#include "ui/main_window.hpp"

#include <QApplication>

int main(int argc, char** argv)
{
    QApplication app(argc, argv);
    ns::ui::MainWindow w;
    w.resize(1280, 800);
    w.show();
    return app.exec();
}
