#include "app/window/fiducial_registration.hpp"

#include <QHeaderView>
#include <QLabel>
#include <QPushButton>
#include <QTableWidget>
#include <QVBoxLayout>
#include <cmath>

namespace ns::app {

namespace {

QString mm3(const Vec3& m)
{
    return QStringLiteral("%1, %2, %3")
        .arg(m.x() * 1e3, 0, 'f', 1)
        .arg(m.y() * 1e3, 0, 'f', 1)
        .arg(m.z() * 1e3, 0, 'f', 1);
}

QString mm(double m, int decimals = 2)
{
    return QString::number(m * 1e3, 'f', decimals);
}

} // namespace

FiducialRegistration::FiducialRegistration(QWidget* parent) : QWidget(parent)
{
    setObjectName(QStringLiteral("fiducialRegistration"));
    auto* layout = new QVBoxLayout(this);
    layout->setContentsMargins(0, 0, 0, 0);
    auto* title = new QLabel(tr("<b>Fiducial registration</b>: image to robot"), this);
    layout->addWidget(title);
    table_ = new QTableWidget(0, kColumnCount, this);
    table_->setObjectName(QStringLiteral("fiducialsTable"));
    table_->setAccessibleName(tr("Fiducials"));
    table_->setAccessibleDescription(tr("The beads found in the image: use (check box), image position (LPS, mm), "
                                        "robot position (mm), registration error (mm)"));
    table_->setHorizontalHeaderLabels({tr("Use"), tr("Image (mm)"), tr("Robot (mm)"), tr("Error (mm)")});
    table_->setSelectionBehavior(QAbstractItemView::SelectRows);
    table_->setSelectionMode(QAbstractItemView::SingleSelection);
    table_->setEditTriggers(QAbstractItemView::NoEditTriggers);
    table_->verticalHeader()->setVisible(false);
    table_->horizontalHeader()->setSectionResizeMode(QHeaderView::ResizeToContents);
    table_->horizontalHeader()->setStretchLastSection(true);
    layout->addWidget(table_, 1);
    touch_ = new QPushButton(tr("Touch fiducial"), this);
    touch_->setAccessibleName(tr("Touch fiducial"));
    touch_->setToolTip(tr("The selected fiducial's robot position is where the needle tip is now"));
    simulated_ = new QPushButton(tr("Use simulated rig's bead positions"), this);
    simulated_->setAccessibleName(tr("Use simulated rig's bead positions"));
    simulated_->setToolTip(tr("Simulated rig only: the robot positions are the phantom's beads as configured, "
                              "not measured"));
    simulated_->setVisible(false);
    register_ = new QPushButton(tr("Register"), this);
    register_->setAccessibleName(tr("Register"));
    result_ = new QLabel(tr("No fiducials: load an image"), this);
    result_->setAccessibleName(tr("Registration"));
    result_->setWordWrap(true);
    result_->setTextInteractionFlags(Qt::TextSelectableByMouse);
    layout->addWidget(touch_);
    layout->addWidget(simulated_);
    layout->addWidget(register_);
    layout->addWidget(result_);
    connect(touch_, &QPushButton::clicked, this, [this] { touchFiducial(); });
    connect(simulated_, &QPushButton::clicked, this, [this] { useSimulatedBeads(); });
    connect(register_, &QPushButton::clicked, this, [this] { registerFiducials(); });
    connect(table_, &QTableWidget::itemChanged, this, [this](QTableWidgetItem* item) {
        if (!filling_ && item->column() == kUseColumn) setIncluded(item->row(), item->checkState() == Qt::Checked);
    });
    updateButtons();
}

void FiducialRegistration::setImageFiducials(const std::vector<Vec3>& lps)
{
    fiducials_.clear();
    for (const Vec3& p : lps)
        fiducials_.push_back({p, std::nullopt, true, std::nullopt});
    registration_.reset();
    registeredImage_.clear();
    fillTable();
    showResult(fiducials_.empty()
                   ? tr("No fiducial beads found in the image: it cannot be registered")
                   : tr("%n bead(s) found: give each its robot position, then Register", nullptr, count()),
               fiducials_.empty());
    updateButtons();
}

void FiducialRegistration::setTip(const std::optional<Vec3>& robot)
{
    const bool had = tip_.has_value();
    tip_ = robot;
    if (had != tip_.has_value()) updateButtons();
}

void FiducialRegistration::setSimulatedBeads(const std::vector<Vec3>& robot)
{
    simulatedBeads_ = robot;
    simulated_->setVisible(!simulatedBeads_.empty());
    updateButtons();
}

void FiducialRegistration::setTarget(const std::optional<Vec3>& lps)
{
    target_ = lps;
    if (registration_) showRegistered();
}

void FiducialRegistration::fillTable()
{
    filling_ = true;
    table_->setRowCount(count());
    for (int r = 0; r < count(); ++r) {
        for (int c = 0; c < kColumnCount; ++c) {
            if (!table_->item(r, c)) table_->setItem(r, c, new QTableWidgetItem);
        }
        QTableWidgetItem* use = table_->item(r, kUseColumn);
        use->setFlags(Qt::ItemIsEnabled | Qt::ItemIsSelectable | Qt::ItemIsUserCheckable);
        use->setText(QString::number(r + 1));
        showRow(r);
    }
    filling_ = false;
}

void FiducialRegistration::showRow(int row)
{
    const Fiducial& f = fiducials_.at(static_cast<std::size_t>(row));
    const bool filling = filling_;
    filling_ = true;
    table_->item(row, kUseColumn)->setCheckState(f.included ? Qt::Checked : Qt::Unchecked);
    table_->item(row, kImageColumn)->setText(mm3(f.image));
    table_->item(row, kRobotColumn)->setText(f.robot ? mm3(*f.robot) : tr("not touched"));
    QString error = f.error ? mm(*f.error) : QString();
    if (f.error && !f.included) error += tr(" (not used)");
    table_->item(row, kErrorColumn)->setText(error);
    filling_ = filling;
}

void FiducialRegistration::setRobotPosition(int row, const Vec3& robot)
{
    fiducials_.at(static_cast<std::size_t>(row)).robot = robot;
    forgetRegistration();
    showRow(row);
    updateButtons();
}

void FiducialRegistration::setIncluded(int row, bool included)
{
    fiducials_.at(static_cast<std::size_t>(row)).included = included;
    forgetRegistration();
    showRow(row);
    updateButtons();
}

void FiducialRegistration::forgetRegistration()
{
    // The fiducials changed: the shown errors and transform no longer belong to them.
    if (!registration_) return;
    registration_.reset();
    for (int r = 0; r < count(); ++r) {
        fiducials_[static_cast<std::size_t>(r)].error.reset();
        showRow(r);
    }
    showResult(tr("Fiducials changed: Register again (the views keep the last registration)"), false);
}

bool FiducialRegistration::touchFiducial()
{
    if (!tip_ || fiducials_.empty()) return false;
    int row = table_->currentRow();
    if (row < 0) {
        for (int r = 0; r < count() && row < 0; ++r) {
            if (!fiducials_[static_cast<std::size_t>(r)].robot) row = r;
        }
    }
    if (row < 0) return false;
    setRobotPosition(row, *tip_);
    table_->selectRow(std::min(row + 1, count() - 1)); // on to the next bead
    showResult(tr("Fiducial %1 touched at (%2) mm").arg(row + 1).arg(mm3(*tip_)), false);
    return true;
}

bool FiducialRegistration::useSimulatedBeads()
{
    if (simulatedBeads_.empty() || fiducials_.empty()) return false;
    if (simulatedBeads_.size() != fiducials_.size()) {
        showResult(tr("Refused: %1 beads found in the image, %2 on the simulated rig: pair them by touching")
                       .arg(count())
                       .arg(simulatedBeads_.size()),
                   true);
        return false;
    }
    std::vector<Vec3> image;
    for (const Fiducial& f : fiducials_)
        image.push_back(f.image);
    const Result<imaging::UnorderedRegistration> paired = imaging::registerUnordered(image, simulatedBeads_);
    if (!paired) {
        showResult(tr("Refused: the simulated beads cannot be paired: %1")
                       .arg(QString::fromStdString(paired.error().message())),
                   true);
        return false;
    }
    for (std::size_t i = 0; i < fiducials_.size(); ++i)
        fiducials_[i].robot = simulatedBeads_[paired->pairing[i]];
    forgetRegistration();
    for (int r = 0; r < count(); ++r)
        showRow(r);
    updateButtons();
    showResult(tr("Robot positions: the simulated rig's %1 beads as configured (not measured); Register").arg(count()),
               false);
    return true;
}

bool FiducialRegistration::registerFiducials()
{
    std::vector<Vec3> image, robot;
    for (const Fiducial& f : fiducials_) {
        if (f.included && f.robot) {
            image.push_back(f.image);
            robot.push_back(*f.robot);
        }
    }
    if (image.size() < 3) {
        showResult(tr("Refused: %1 included fiducial(s) with a robot position; a registration needs at least 3")
                       .arg(image.size()),
                   true);
        return false;
    }
    Result<imaging::Registration> r = imaging::registerPaired(image, robot);
    if (!r) {
        showResult(tr("Refused: %1").arg(QString::fromStdString(r.error().message())), true);
        return false;
    }
    // Every fiducial's error under the transform: the excluded ones are an independent check.
    for (int row = 0; row < count(); ++row) {
        Fiducial& f = fiducials_[static_cast<std::size_t>(row)];
        f.error.reset();
        if (f.robot) f.error = (r->imageToRobot.apply(f.image) - *f.robot).norm();
        showRow(row);
    }
    if (r->fre > kMaxFre) {
        showResult(tr("Refused: FRE %1 mm is above the limit of %2 mm (a fiducial mistouched? exclude the one with "
                      "the largest error)")
                       .arg(mm(r->fre))
                       .arg(mm(kMaxFre, 1)),
                   true);
        return false;
    }
    registration_ = std::move(r).value();
    registeredImage_ = image;
    showRegistered();
    emit registered(registration_->imageToRobot,
                    tr("by %1 fiducials, FRE %2 mm").arg(image.size()).arg(mm(registration_->fre, 3)));
    return true;
}

std::optional<double> FiducialRegistration::predictedTre() const
{
    if (!registration_ || !target_) return std::nullopt;
    const double n = static_cast<double>(registeredImage_.size());
    // The fiducial localisation error the FRE implies (E[FRE^2] = (1 - 2/N) FLE^2).
    const double fle = registration_->fre / std::sqrt(1.0 - 2.0 / n);
    return imaging::expectedTre(registeredImage_, *target_, fle);
}

void FiducialRegistration::showRegistered()
{
    QString text =
        tr("Registered: FRE %1 mm over %2 fiducials").arg(mm(registration_->fre, 3)).arg(registeredImage_.size());
    const std::optional<double> tre = predictedTre();
    text += tre ? tr("; predicted TRE at the target %1 mm").arg(mm(*tre, 3))
                : tr("; pick the target for its predicted TRE");
    for (const std::string& w : registration_->warnings)
        text += tr("; warning: %1").arg(QString::fromStdString(w));
    showResult(text, false);
}

void FiducialRegistration::showResult(const QString& text, bool error)
{
    result_->setText(text);
    result_->setStyleSheet(error ? QStringLiteral("color: #e04040;") : QString());
}

void FiducialRegistration::updateButtons()
{
    touch_->setEnabled(tip_.has_value() && !fiducials_.empty());
    simulated_->setEnabled(!fiducials_.empty());
    register_->setEnabled(!fiducials_.empty());
}

} // namespace ns::app
