#include "ui/image_views_panel.hpp"

#include <QCheckBox>
#include <QComboBox>
#include <QGridLayout>
#include <QLabel>
#include <QPushButton>
#include <QVBoxLayout>

namespace ns::ui {

ImageViewsPanel::ImageViewsPanel(QWidget* parent) : QWidget(parent)
{
    setObjectName(QStringLiteral("imageViewsPanel"));
    auto* layout = new QVBoxLayout(this);
    layout->setContentsMargins(4, 4, 4, 4);
    buildControls(layout);
    auto* grid = new QGridLayout;
    grid->setSpacing(3);
    for (SliceOrientation o : kSliceOrientations) {
        const int n = static_cast<int>(o);
        auto* v = new SliceView(o, this);
        v->setMinimumSize(200, 160);
        v->setObjectName(QStringLiteral("sliceView%1").arg(n));
        views_[static_cast<std::size_t>(n)] = v;
        grid->addWidget(v, n / 3, n % 3);
        connectView(v);
    }
    layout->addLayout(grid, 1);
    volumeLabel_ = new QLabel(tr("No image loaded"), this);
    volumeLabel_->setAccessibleName(tr("Loaded image"));
    volumeLabel_->setWordWrap(true);
    volumeLabel_->setTextInteractionFlags(Qt::TextSelectableByMouse);
    pickLabel_ = new QLabel(tr("Click a patient's plane to pick the target, Shift+click for the entry"), this);
    pickLabel_->setAccessibleName(tr("Picked point"));
    pickLabel_->setWordWrap(true);
    crosshairLabel_ =
        new QLabel(tr("Keyboard: focus a patient's plane (Tab), arrows move the crosshair, Enter picks"), this);
    crosshairLabel_->setAccessibleName(tr("Crosshair"));
    crosshairLabel_->setWordWrap(true);
    layout->addWidget(volumeLabel_);
    layout->addWidget(pickLabel_);
    layout->addWidget(crosshairLabel_);
}

void ImageViewsPanel::buildControls(QBoxLayout* layout)
{
    auto* row = new QHBoxLayout;
    load_ = new QPushButton(tr("Load images…"), this);
    load_->setAccessibleName(tr("Load images"));
    load_->setToolTip(tr("A NRRD or MetaImage file, or a folder of a DICOM series"));
    phantom_ = new QPushButton(tr("Phantom CT"), this);
    phantom_->setAccessibleName(tr("Phantom CT"));
    phantom_->setToolTip(tr("The simulated phantom's own CT, registered by its known placement"));
    phantom_->setVisible(false);
    preset_ = new QComboBox(this);
    preset_->setAccessibleName(tr("Window/level preset"));
    for (const WindowLevelPreset& p : kWindowLevelPresets) {
        preset_->addItem(tr("%1 (W %2, L %3)").arg(tr(p.name)).arg(p.windowLevel.window).arg(p.windowLevel.level));
    }
    overlays_ = new QCheckBox(tr("Overlays"), this);
    overlays_->setAccessibleName(tr("Overlays"));
    overlays_->setChecked(true);
    row->addWidget(load_);
    row->addWidget(phantom_);
    row->addSpacing(12);
    auto* presetLabel = new QLabel(tr("&Window/level:"), this);
    presetLabel->setBuddy(preset_);
    row->addWidget(presetLabel);
    row->addWidget(preset_);
    row->addWidget(overlays_);
    row->addStretch(1);
    layout->addLayout(row);
    connect(load_, &QPushButton::clicked, this, &ImageViewsPanel::loadRequested);
    connect(phantom_, &QPushButton::clicked, this, &ImageViewsPanel::phantomRequested);
    connect(preset_, &QComboBox::activated, this, [this](int i) {
        if (i >= 0 && i < static_cast<int>(kWindowLevelPresets.size()))
            applyWindowLevel(kWindowLevelPresets[static_cast<std::size_t>(i)].windowLevel);
    });
    connect(overlays_, &QCheckBox::toggled, this, [this](bool on) {
        for (SliceView* v : views_)
            v->setOverlaysVisible(on);
    });
}

void ImageViewsPanel::connectView(SliceView* v)
{
    connect(v, &SliceView::windowLevelChanged, this, [this](const WindowLevel& wl) {
        if (!syncing_) applyWindowLevel(wl);
    });
    connect(v, &SliceView::targetPicked, this, [this](const ImagePick& p) { showPick(p, false); });
    connect(v, &SliceView::entryPicked, this, [this](const ImagePick& p) { showPick(p, true); });
    connect(v, &SliceView::crosshairMoved, this, [this](const QString& text) { crosshairLabel_->setText(text); });
}

void ImageViewsPanel::applyWindowLevel(const WindowLevel& wl)
{
    syncing_ = true;
    for (SliceView* v : views_)
        v->setWindowLevel(wl);
    syncing_ = false;
    int preset = -1;
    for (std::size_t i = 0; i < kWindowLevelPresets.size(); ++i) {
        if (kWindowLevelPresets[i].windowLevel == wl) preset = static_cast<int>(i);
    }
    preset_->setCurrentIndex(preset);
}

void ImageViewsPanel::showPick(const ImagePick& pick, bool entry)
{
    for (SliceView* v : views_)
        v->showPoint(pick.lps); // the other patient's planes through the point
    pickLabel_->setText(tr("%1: LPS (%2, %3, %4) mm, voxel (%5, %6, %7)")
                            .arg(entry ? tr("Entry") : tr("Target"))
                            .arg(pick.lps.x() * 1e3, 0, 'f', 1)
                            .arg(pick.lps.y() * 1e3, 0, 'f', 1)
                            .arg(pick.lps.z() * 1e3, 0, 'f', 1)
                            .arg(pick.ijk.x(), 0, 'f', 1)
                            .arg(pick.ijk.y(), 0, 'f', 1)
                            .arg(pick.ijk.z(), 0, 'f', 1));
    if (entry) {
        emit entryPicked(pick);
    } else {
        emit targetPicked(pick);
    }
}

void ImageViewsPanel::setState(const ImageViewState& state)
{
    for (SliceView* v : views_)
        v->setState(state);
}

void ImageViewsPanel::setVolumeText(const QString& text, bool error)
{
    volumeLabel_->setText(text);
    volumeLabel_->setStyleSheet(error ? QStringLiteral("color: #e04040;") : QString());
}

void ImageViewsPanel::setPhantomAvailable(bool available)
{
    phantom_->setVisible(available);
}

} // namespace ns::ui
