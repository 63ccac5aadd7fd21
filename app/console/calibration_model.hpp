#pragma once
// The calibration panel's logic, without widgets: the editable fields of the rig configuration
// (grouped, with their units), staged edits validated at once with the loaders' own checks
// (rig::validateRigConfig), the review list (field, old, new), the save on confirmation (the
// file replaced atomically with a .bak, the audit log appended) and the encoder zeroing at the
// master's home pose. Plain C++ (the widget in calibration_panel only presents it). Edge code.
#include "core/config/config_file.hpp"
#include "core/kinematics/master_geometry.hpp"
#include "core/text/result.hpp"

#include <array>
#include <chrono>
#include <optional>
#include <string>
#include <vector>

namespace ns::app {

/// How a value is edited: Number/Integer/Text in a line edit, Boolean as a checkbox, Sign (+1/-1)
/// and Choice (one of `choices`, text values) as a combo box.
enum class CalibrationValueKind { Number, Integer, Sign, Boolean, Text, Choice };

/// One editable value of the configuration.
struct CalibrationField {
    std::string group; ///< "Master geometry", "Master chain 2", "Slave geometry", "Limits", ...
    std::string field; ///< loader-style path: "master.chains[1].encoder_offset_deg"
    std::string label; ///< "encoder offset"
    std::string unit;  ///< "deg", "mm", "Hz", "bit/s", ... ("" for plain numbers)
    CalibrationValueKind kind = CalibrationValueKind::Number;
    std::vector<std::string> choices; ///< Choice: the values allowed (e.g. the bus names)
};

/// What a staged edit or the candidate configuration failed on: the loader's field and reason.
struct CalibrationProblem {
    std::string field;
    std::string reason;
    std::string text() const { return field + ": " + reason; }
};

/// The encoder zeroing at the mechanical home (R = I, KINEMATICS.md): per chain the offset that
/// maps the measured encoder angle onto the home joint angle, phi1 = dir * encoder + offset.
struct EncoderZeroing {
    std::array<double, 4> homeJoint{};    ///< rad, expected phi1 at home (IK of the geometry)
    std::array<double, 4> encoderAngle{}; ///< rad, the measured encoder angles
    std::array<double, 4> newOffset{};    ///< rad, wrapped to [-pi, pi)
    std::array<double, 4> correction{};   ///< rad, newOffset - old offset, wrapped
    double largestCorrection = 0;         ///< rad, |correction| max
};

/// `geometry` is the one the measurement was taken with (the running configuration's: the
/// measured phi1 = jointFromEncoder(encoder) under its offsets and directions).
/// An Error ("master", ...) when the geometry has no home pose solution.
Result<EncoderZeroing> zeroEncodersAtHome(const MasterGeometry& geometry, const std::array<double, 4>& measuredJoint);

class CalibrationModel {
public:
    /// `config` is the configuration as loaded from `configPath` (the file the save rewrites).
    CalibrationModel(Json config, std::string configPath);

    const std::vector<CalibrationField>& fields() const { return fields_; }
    const CalibrationField* find(const std::string& field) const;
    const Json& current() const { return current_; }
    const std::string& configPath() const { return path_; }
    /// The saved value of a field (null Json when absent), and its text in the panel.
    Json currentValue(const std::string& field) const;
    static std::string valueText(const Json& v);

    /// Stages `text` for the field (parsed by its kind: a number, an integer, +1/-1, true/false,
    /// text, one of the choices). A value that does not parse is not staged: the problem names the field. A value
    /// equal to the saved one un-stages the field. After every change the whole candidate is
    /// validated; problem() tells what the loaders refuse (usually the field just edited).
    std::optional<CalibrationProblem> stage(const std::string& field, const std::string& text);
    void stageValue(const std::string& field, const Json& value);
    void unstage(const std::string& field);
    void discard(); ///< every staged edit dropped
    bool hasStaged() const { return !staged_.empty(); }
    std::optional<Json> stagedValue(const std::string& field) const;

    /// The saved configuration with every staged edit applied.
    Json candidate() const;
    /// Why the edits cannot be saved: a typed value that does not parse (the first such field),
    /// else what the loaders refuse in the candidate; nullopt when the candidate passes.
    std::optional<CalibrationProblem> problem() const;
    /// The typed value of `field` that did not parse, if any.
    std::optional<CalibrationProblem> inputProblem(const std::string& field) const;
    /// The review list: field, old, new, in the order the fields are listed.
    std::vector<ConfigChange> changes() const;

    /// Confirmation: validates the candidate again, writes it into the configuration file
    /// (atomically, FILE.bak kept), appends one audit line per change to FILE.audit.jsonl
    /// (who, when, field, old, new), and makes the candidate the saved configuration. Nothing is
    /// written when the candidate is refused or the file cannot be written: the Error names the
    /// field (or the file) and the reason. Returns the changes saved.
    Result<std::vector<ConfigChange>>
    save(const std::string& who, std::chrono::system_clock::time_point when = std::chrono::system_clock::now());

    /// Stages the four chains' encoder_offset_deg from a zeroing (rounded to 1e-6 deg).
    void stageZeroing(const EncoderZeroing& zeroing);

private:
    void revalidate();

    Json current_;
    std::string path_;
    std::vector<CalibrationField> fields_;
    std::vector<std::pair<std::string, Json>> staged_; ///< in fields_ order
    std::optional<CalibrationProblem> problem_;
    std::vector<CalibrationProblem> inputProblems_;
};

/// A configuration path as the person sees it in the panel, one-based and named: a listed field
/// by its group and label ("master.chains[0].encoder_offset_deg" -> "Master chain 1 › encoder
/// offset (deg)", "can.buses[1].fd" -> "CAN buses › slave: CAN FD"), any other path segment by
/// segment ("slave.legs[1]" -> "Slave › Leg 2", "can.nodes[3].id" -> "CAN › Node NAME › id",
/// named from the configuration). The file and the audit log keep the JSON path.
std::string displayFieldName(const Json& config, const std::string& field);
/// `text` with every configuration path in it ("chains[0]", "master.chains[2].elbow") replaced by
/// its displayFieldName.
std::string displayPathsIn(const Json& config, const std::string& text);

/// The fields the panel offers for a configuration (only keys the configuration has).
std::vector<CalibrationField> calibrationFields(const Json& config);
/// Display unit of a key from its suffix ("_deg" -> "deg", "_nominal_bitrate_bps" -> "bit/s").
std::string unitOfKey(const std::string& key);

} // namespace ns::app
