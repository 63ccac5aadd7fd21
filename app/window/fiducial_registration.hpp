#pragma once
// The Images window's registration, image -> robot (issue 12): the "Fiducials" table lists the
// beads core/imaging's detector found in the loaded image (image position, LPS mm), each with its
// robot position (the slave's base frame, mm) and, once registered, its error (mm). A fiducial's
// robot position comes from touching it with the needle tip ("Touch fiducial": the selected row
// takes the tip of the loop's latest snapshot, the slave's forward kinematics) or, on the
// simulated rig only, from the phantom's known bead positions ("Use simulated rig's bead
// positions": paired with the image's beads by the least FRE, imaging::registerUnordered). A
// row's check box includes or excludes it. "Register" solves the rigid transform
// (imaging::registerPaired) over the included rows with a robot position and shows the FRE, each
// fiducial's error (an excluded one's too, as a check) and Fitzpatrick's predicted TRE at the
// picked target; it refuses, saying why, with fewer than 3 such rows, (exactly) collinear
// fiducials, or an FRE above kMaxFre. An accepted registration is emitted (registered()); the
// Images window hands it to its views (ImageGuidance::setImages).
#include "core/imaging/registration.hpp"
#include "core/kinematics/rotations.hpp"

#include <QWidget>
#include <optional>
#include <vector>

class QLabel;
class QPushButton;
class QTableWidget;

namespace ns::app {

class FiducialRegistration : public QWidget {
    Q_OBJECT
public:
    /// m: a registration whose FRE is above this is refused (a fiducial mistouched or misdetected).
    static constexpr double kMaxFre = 2e-3;
    enum Column { kUseColumn, kImageColumn, kRobotColumn, kErrorColumn, kColumnCount };

    struct Fiducial {
        Vec3 image = Vec3::Zero(); ///< m, LPS
        std::optional<Vec3> robot; ///< m, the slave's base frame (none: not touched)
        bool included = true;
        std::optional<double> error; ///< m, under the last registration
    };

    explicit FiducialRegistration(QWidget* parent = nullptr);

    /// A new image's fiducials (LPS, m): every row included, no robot position, nothing registered.
    void setImageFiducials(const std::vector<Vec3>& lps);
    /// The needle tip now (robot, m), or none (no pose yet: "Touch fiducial" is disabled).
    void setTip(const std::optional<Vec3>& robot);
    /// The simulated rig's bead positions (robot, m), offering their button; empty: not offered.
    void setSimulatedBeads(const std::vector<Vec3>& robot);
    /// The picked target (LPS, m) the TRE is predicted at; none: not predicted.
    void setTarget(const std::optional<Vec3>& lps);

    /// The row's robot position (m) / inclusion, as touching it or its check box does.
    void setRobotPosition(int row, const Vec3& robot);
    void setIncluded(int row, bool included);
    /// "Touch fiducial": the selected row (the first without a robot position if none is
    /// selected) takes the tip; false without a tip or a row.
    bool touchFiducial();
    /// "Use simulated rig's bead positions"; false (said why) when the counts differ or the
    /// pairing is refused.
    bool useSimulatedBeads();
    /// "Register": true and registered() emitted, or false with the refusal shown.
    bool registerFiducials();

    int count() const { return static_cast<int>(fiducials_.size()); }
    std::optional<Vec3> robotPosition(int row) const { return fiducials_.at(static_cast<std::size_t>(row)).robot; }
    const Fiducial& fiducial(int row) const { return fiducials_.at(static_cast<std::size_t>(row)); }
    /// The last accepted registration (none before the first, or after a new image).
    const std::optional<imaging::Registration>& registration() const { return registration_; }
    /// The predicted TRE (m) at the target, when registered and a target is picked.
    std::optional<double> predictedTre() const;

    QTableWidget* table() const { return table_; }
    QPushButton* touchButton() const { return touch_; }
    QPushButton* simulatedButton() const { return simulated_; }
    QPushButton* registerButton() const { return register_; }
    QLabel* resultLabel() const { return result_; }

signals:
    /// An accepted registration: the transform and a line for the image's description ("by 6
    /// fiducials, FRE 0.002 mm").
    void registered(const ns::imaging::RigidTransform& imageToRobot, const QString& summary);

private:
    void fillTable();
    void showRow(int row);
    void showResult(const QString& text, bool error);
    void showRegistered();
    void updateButtons();
    void forgetRegistration();

    std::vector<Fiducial> fiducials_;
    std::vector<Vec3> simulatedBeads_;
    std::optional<Vec3> tip_, target_;
    std::optional<imaging::Registration> registration_;
    std::vector<Vec3> registeredImage_; ///< the fiducials the registration used (LPS), for the TRE
    bool filling_ = false;

    QTableWidget* table_ = nullptr;
    QPushButton* touch_ = nullptr;
    QPushButton* simulated_ = nullptr;
    QPushButton* register_ = nullptr;
    QLabel* result_ = nullptr;
};

} // namespace ns::app
