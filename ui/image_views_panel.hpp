#pragma once
// The "Images" panel (issue 12): the six image views (ui/slice_view) in a 2 x 3 grid, the patient's
// planes on top and the needle's below, with "Load images…" and, on the simulated rig, "Phantom CT"
// (requests: the application layer loads), the window/level preset for all views, the overlays
// switch, the loaded volume's line (or the reader's error), the last pick and the keyboard's
// crosshair ("Crosshair": where Enter would pick, read by a screen reader). A pick on one
// patient's plane moves the other two through the point; window/level changed in one view applies
// to all. It presents and forwards: what a pick does to the plan is the application's.
#include "ui/slice_view.hpp"

#include <QWidget>
#include <array>

class QBoxLayout;
class QCheckBox;
class QComboBox;
class QLabel;
class QPushButton;

namespace ns::ui {

class ImageViewsPanel : public QWidget {
    Q_OBJECT
public:
    explicit ImageViewsPanel(QWidget* parent = nullptr);

    /// Shows the state in all six views.
    void setState(const ImageViewState& state);
    /// The volume's line ("232 x 232 x 76, 0.50 x 0.50 x 1.00 mm, CT, LPS ...") or, as an error,
    /// the reader's message naming the file and the reason.
    void setVolumeText(const QString& text, bool error);
    /// Offers "Phantom CT" (the simulated rig's own image).
    void setPhantomAvailable(bool available);

    SliceView* view(SliceOrientation o) const { return views_[static_cast<std::size_t>(o)]; }
    QPushButton* loadButton() const { return load_; }
    QPushButton* phantomButton() const { return phantom_; }
    QComboBox* presetBox() const { return preset_; }
    QCheckBox* overlaysBox() const { return overlays_; }
    QLabel* volumeLabel() const { return volumeLabel_; }
    QLabel* pickLabel() const { return pickLabel_; }
    /// The focused patient's plane's keyboard crosshair (SliceView::crosshairText()).
    QLabel* crosshairLabel() const { return crosshairLabel_; }

signals:
    void loadRequested();
    void phantomRequested();
    void targetPicked(const ns::ui::ImagePick& pick);
    void entryPicked(const ns::ui::ImagePick& pick);

private:
    void buildControls(QBoxLayout* layout);
    void connectView(SliceView* v);
    void applyWindowLevel(const WindowLevel& wl);
    void showPick(const ImagePick& pick, bool entry);

    std::array<SliceView*, kSliceOrientationCount> views_{};
    QPushButton* load_ = nullptr;
    QPushButton* phantom_ = nullptr;
    QComboBox* preset_ = nullptr;
    QCheckBox* overlays_ = nullptr;
    QLabel* volumeLabel_ = nullptr;
    QLabel* pickLabel_ = nullptr;
    QLabel* crosshairLabel_ = nullptr;
    bool syncing_ = false;
};

} // namespace ns::ui
