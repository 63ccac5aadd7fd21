#include "app/console/calibration_model.hpp"

#include "core/kinematics/master_kinematics.hpp"
#include "core/kinematics/rotations.hpp"
#include "core/text/number_text.hpp"
#include "hardware/rig/rig_config.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <regex>
#include <utility>

namespace ns::app {
namespace {

using Kind = CalibrationValueKind;

struct KeySpec {
    const char* key;
    const char* label;
    Kind kind = Kind::Number;
};

bool has(const Json& j, const std::string& field)
{
    return j.contains(Json::json_pointer(jsonPointerOf(field)));
}

std::string prettyKey(std::string key)
{
    static const char* kSuffixes[] = {
        "_n_s_per_m", "_nm_s_per_rad", "_nm_per_rad", "_n_per_mm", "_n_per_s", "_mm_per_s2", "_mm_per_s", "_deg_per_s",
        "_bps",       "_deg",          "_mm",         "_hz",       "_us",      "_ms",        "_nm",       "_n"};
    for (const char* s : kSuffixes) {
        const std::string suffix(s);
        if (key.size() > suffix.size() && key.ends_with(suffix)) {
            key.resize(key.size() - suffix.size());
            break;
        }
    }
    std::replace(key.begin(), key.end(), '_', ' ');
    return key;
}

} // namespace

std::string unitOfKey(const std::string& key)
{
    static const std::pair<const char*, const char*> kUnits[] = {
        {"counts_per_rev", "counts/rev"},
        {"counts_per_mm", "counts/mm"}, // before "_mm"
        {"_n_s_per_m", "N s/m"},
        {"_nm_s_per_rad", "N m s/rad"},
        {"_nm_per_rad", "N m/rad"},
        {"_n_per_mm2", "N/mm²"},
        {"_n_per_mm", "N/mm"},
        {"_n_per_s", "N/s"},
        {"_mm_per_s2", "mm/s²"},
        {"_mm_per_s", "mm/s"},
        {"_deg_per_s", "deg/s"},
        {"_bps", "bit/s"},
        {"_deg", "deg"},
        {"_mm", "mm"},
        {"_hz", "Hz"},
        {"_us", "µs"},
        {"_ms", "ms"},
        {"_nm", "N m"},
        {"_n", "N"},

    };
    for (const auto& [suffix, unit] : kUnits) {
        const std::string s(suffix);
        if (key.size() >= s.size() && key.ends_with(s)) return unit;
    }
    return "";
}

namespace {

std::vector<std::string> busNames(const Json& config)
{
    std::vector<std::string> names;
    if (!config.contains("can") || !config["can"].contains("buses") || !config["can"]["buses"].is_array()) return names;
    for (const Json& b : config["can"]["buses"])
        if (b.is_object() && b.contains("name") && b["name"].is_string()) names.push_back(b["name"].get<std::string>());
    return names;
}

/// The fields found in one configuration, in the order the panel shows them.
struct FieldCollector {
    const Json& config;
    std::vector<CalibrationField> out;

    /// The keys present under `prefix` (a JSON path), in group `group`.
    void addAll(const std::string& group, const std::string& prefix, std::initializer_list<KeySpec> keys)
    {
        for (const KeySpec& k : keys) {
            const std::string field = prefix + "." + k.key;
            if (!has(config, field)) continue;
            out.push_back({group, field, k.label[0] ? k.label : prettyKey(k.key), unitOfKey(k.key), k.kind, {}});
        }
    }
    /// Puts "name: " before the labels of the fields from `first` on.
    void prefixLabels(std::size_t first, const std::string& name)
    {
        for (std::size_t k = first; k < out.size(); ++k)
            out[k].label = name + ": " + out[k].label;
    }
};

void addMasterFields(FieldCollector& c)
{
    c.addAll("Master geometry", "master",
             {{"workspace_tilt_deg", "workspace tilt"},
              {"workspace_roll_deg", "workspace roll"},
              {"handle_stroke_mm", "handle stroke"}});
    const Json& config = c.config;
    if (!config.contains("master") || !config["master"].contains("chains")) return;
    for (std::size_t i = 0; i < config["master"]["chains"].size(); ++i) {
        c.addAll("Master chain " + std::to_string(i + 1), "master.chains[" + std::to_string(i) + "]",
                 {{"encoder_offset_deg", "encoder offset"},
                  {"encoder_direction", "encoder direction", Kind::Sign},
                  {"alpha01_deg", "alpha01"},
                  {"alpha12_deg", "alpha12"},
                  {"alpha23_deg", "alpha23"},
                  {"alpha34_deg", "alpha34"},
                  {"gamma01_deg", "gamma01"},
                  {"gamma34_deg", "gamma34"},
                  {"elbow", "elbow", Kind::Sign}});
    }
}

/// The slave's geometry, then the limits (slave strokes, safety, haptics, handle force).
void addSlaveAndLimitFields(FieldCollector& c)
{
    c.addAll("Slave geometry", "slave",
             {{"base_radius_mm", "base radius"},
              {"top_radius_mm", "top radius"},
              {"base_offset_deg", "base offset"},
              {"top_offset_deg", "top offset"},
              {"plate_distance_nominal_mm", "plate distance, nominal"},
              {"needle_length_mm", "needle length"}});
    c.addAll("Limits", "slave",
             {{"tilt_limit_deg", "slave tilt limit"},
              {"roll_limit_deg", "slave roll limit"},
              {"plate_distance_min_mm", "plate distance, min"},
              {"plate_distance_max_mm", "plate distance, max"},
              {"leg_min_mm", "leg length, min"},
              {"leg_max_mm", "leg length, max"},
              {"needle_stroke_mm", "needle stroke"}});
    c.addAll("Limits", "safety",
             {{"force_limit_n", "needle force limit"},
              {"residual_limit_deg", "master FK residual limit"},
              {"tracking_error_mm", "tracking error limit"}});
    c.addAll("Limits", "teleop.haptics", {{"max_joint_torque_nm", "master joint torque, max"}});
    c.addAll("Limits", "force",
             {{"handle_saturation_n", "handle force, max"}, {"rate_limit_n_per_s", "handle force rate limit"}});
}

/// Scaling, the force sensor and the filters (the "Control" tab).
void addControlFields(FieldCollector& c)
{
    c.addAll(
        "Scaling", "teleop",
        {{"orientation_scale", "orientation (master : slave)"}, {"insertion_scale", "insertion (handle : needle)"}});
    c.addAll("Force sensor", "force",
             {{"tare_samples", "tare samples", Kind::Integer},
              {"scale", "force feedback gain"},
              {"damping_n_s_per_m", "handle damping"}});
    c.addAll("Filters", "force",
             {{"cutoff_hz", "force low-pass cut-off"},
              {"reflection_cutoff_hz", "reflected force low-pass cut-off"},
              {"velocity_cutoff_hz", "handle velocity cut-off"}});
    c.addAll("Filters", "teleop.haptics", {{"velocity_cutoff_hz", "master velocity cut-off"}});
}

/// The SYNC period, then a row of fields per bus and per node, labelled with its name.
void addCanFields(FieldCollector& c)
{
    c.addAll("CAN", "can", {{"period_us", "control period (SYNC)", Kind::Integer}});
    const Json& config = c.config;
    if (!config.contains("can")) return;
    if (config["can"].contains("buses")) {
        const Json& buses = config["can"]["buses"];
        for (std::size_t i = 0; i < buses.size(); ++i) {
            const std::size_t first = c.out.size();
            c.addAll("CAN buses", "can.buses[" + std::to_string(i) + "]",
                     {{"interface", "", Kind::Text},
                      {"fd", "CAN FD", Kind::Boolean},
                      {"nominal_bitrate_bps", "nominal bit rate", Kind::Integer},
                      {"data_bitrate_bps", "data bit rate", Kind::Integer}});
            c.prefixLabels(first, buses[i].value("name", std::to_string(i + 1)));
        }
    }
    if (config["can"].contains("nodes")) {
        const Json& nodes = config["can"]["nodes"];
        for (std::size_t i = 0; i < nodes.size(); ++i) {
            const std::size_t first = c.out.size();
            c.addAll("CAN nodes", "can.nodes[" + std::to_string(i) + "]",
                     {{"id", "node id", Kind::Text},
                      {"bus", "bus", Kind::Choice},
                      {"counts_per_rev", "encoder counts", Kind::Integer},
                      {"counts_per_mm", "encoder counts"},
                      {"rated_torque_nm", "rated torque"},
                      {"range_n", "range"}});
            c.prefixLabels(first, nodes[i].value("name", std::to_string(i + 1)));
            for (std::size_t k = first; k < c.out.size(); ++k)
                if (c.out[k].kind == Kind::Choice) c.out[k].choices = busNames(config);
        }
    }
}

} // namespace

std::vector<CalibrationField> calibrationFields(const Json& config)
{
    FieldCollector c{config, {}};
    addMasterFields(c);
    addSlaveAndLimitFields(c);
    addControlFields(c);
    addCanFields(c);
    return std::move(c.out);
}

namespace {

/// "chains" -> "Chain", "legs" -> "Leg", "nodes" -> "Node", other plurals singular, capitalised.
std::string elementName(std::string array)
{
    if (array.size() > 1 && array.back() == 's') array.pop_back();
    std::replace(array.begin(), array.end(), '_', ' ');
    if (!array.empty()) array[0] = static_cast<char>(std::toupper(static_cast<unsigned char>(array[0])));
    return array;
}

std::string sectionName(const std::string& key)
{
    static const std::pair<const char*, const char*> kNames[] = {
        {"master", "Master"},     {"slave", "Slave"},        {"can", "CAN"},
        {"safety", "Safety"},     {"force", "Force"},        {"teleop", "Teleoperation"},
        {"haptics", "Haptics"},   {"phantom", "Phantom"},    {"loop", "Loop"},
        {"engineer", "Engineer"}, {"procedure", "Procedure"}};
    for (const auto& [k, name] : kNames)
        if (key == k) return name;
    return prettyKey(key);
}

/// One path segment "key" or "key[i]" under `node` (the configuration's object there, or null).
std::string segmentName(const std::string& segment, const Json*& node, bool last)
{
    static const std::regex kIndexed(R"(([A-Za-z_0-9]+)\[(\d+)\])");
    std::smatch m;
    if (std::regex_match(segment, m, kIndexed)) {
        const std::string key = m[1].str();
        const std::size_t i = std::stoul(m[2].str());
        const Json* element = nullptr;
        if (node && node->is_object() && node->contains(key) && (*node)[key].is_array() && i < (*node)[key].size())
            element = &(*node)[key][i];
        node = element;
        if (element && element->is_object() && element->contains("name") && (*element)["name"].is_string())
            return elementName(key) + " " + (*element)["name"].get<std::string>();
        return elementName(key) + " " + std::to_string(i + 1);
    }
    node = node && node->is_object() && node->contains(segment) ? &(*node)[segment] : nullptr;
    if (!last) return sectionName(segment);
    const std::string unit = unitOfKey(segment);
    return prettyKey(segment) + (unit.empty() ? "" : " (" + unit + ")");
}

} // namespace

std::string displayFieldName(const Json& config, const std::string& field)
{
    for (const CalibrationField& f : calibrationFields(config)) {
        if (f.field == field) return f.group + " › " + f.label + (f.unit.empty() ? "" : " (" + f.unit + ")");
    }
    std::vector<std::string> segments;
    std::size_t start = 0;
    while (start <= field.size()) {
        const std::size_t dot = field.find('.', start);
        segments.push_back(field.substr(start, dot == std::string::npos ? std::string::npos : dot - start));
        if (dot == std::string::npos) break;
        start = dot + 1;
    }
    const Json* node = &config;
    std::string out;
    for (std::size_t i = 0; i < segments.size(); ++i) {
        if (segments[i].empty()) continue;
        out += (out.empty() ? "" : " › ") + segmentName(segments[i], node, i + 1 == segments.size());
    }
    return out.empty() ? field : out;
}

std::string displayPathsIn(const Json& config, const std::string& text)
{
    // A path: identifiers joined by dots with at least one [index] in it.
    static const std::regex kPath(R"([A-Za-z_][A-Za-z_0-9]*(\[\d+\])?(\.[A-Za-z_][A-Za-z_0-9]*(\[\d+\])?)*)");
    std::string out;
    auto begin = text.cbegin();
    for (std::sregex_iterator it(text.begin(), text.end(), kPath), end; it != end; ++it) {
        const std::string path = it->str();
        out.append(begin, text.cbegin() + it->position());
        out += path.find('[') != std::string::npos ? displayFieldName(config, path) : path;
        begin = text.cbegin() + it->position() + it->length();
    }
    out.append(begin, text.cend());
    return out;
}

Result<EncoderZeroing> zeroEncodersAtHome(const MasterGeometry& geometry, const std::array<double, 4>& measuredJoint)
{
    const MasterInverseResult ik = solveMasterInverse(geometry, Vec3::Zero());
    if (ik.status != MasterIkStatus::Ok)
        return Error{"master", "the home pose has no inverse kinematics solution for this geometry"};
    EncoderZeroing z;
    for (int m = 0; m < 4; ++m) {
        const auto i = static_cast<std::size_t>(m);
        const MasterChainGeometry& c = geometry.chains[i];
        z.homeJoint[i] = ik.phi[m];
        // The encoder angle the rig measured (it applies no offset: RigState::masterJoint is
        // counts / counts_per_rev x 2 pi; the cycle's phi1 = dir * encoder + offset).
        z.encoderAngle[i] = geometry.encoderFromJoint(m, measuredJoint[i]);
        z.newOffset[i] = wrapAngle(z.homeJoint[i] - c.encoderDirection * z.encoderAngle[i]);
        z.correction[i] = wrapAngle(z.newOffset[i] - c.encoderOffset);
        z.largestCorrection = std::max(z.largestCorrection, std::abs(z.correction[i]));
    }
    return z;
}

CalibrationModel::CalibrationModel(Json config, std::string configPath)
    : current_(std::move(config)), path_(std::move(configPath)), fields_(calibrationFields(current_))
{
}

const CalibrationField* CalibrationModel::find(const std::string& field) const
{
    for (const auto& f : fields_)
        if (f.field == field) return &f;
    return nullptr;
}

Json CalibrationModel::currentValue(const std::string& field) const
{
    const Json::json_pointer p(jsonPointerOf(field));
    return current_.contains(p) ? current_[p] : Json();
}

std::string CalibrationModel::valueText(const Json& v)
{
    if (v.is_string()) return v.get<std::string>();
    if (v.is_null()) return "";
    return v.dump();
}

std::optional<Json> CalibrationModel::stagedValue(const std::string& field) const
{
    for (const auto& [f, v] : staged_)
        if (f == field) return v;
    return std::nullopt;
}

std::optional<CalibrationProblem> CalibrationModel::stage(const std::string& field, const std::string& rawText)
{
    const CalibrationField* f = find(field);
    if (!f) return CalibrationProblem{field, "not an editable field"};
    std::erase_if(inputProblems_, [&](const CalibrationProblem& p) { return p.field == field; });
    const auto refuse = [&](const std::string& reason) {
        std::erase_if(staged_, [&](const auto& s) { return s.first == field; });
        inputProblems_.push_back({field, reason});
        revalidate();
        return inputProblems_.back();
    };
    std::string text = rawText;
    while (!text.empty() && std::isspace(static_cast<unsigned char>(text.back())))
        text.pop_back();
    while (!text.empty() && std::isspace(static_cast<unsigned char>(text.front())))
        text.erase(text.begin());
    Json value;
    switch (f->kind) {
    case Kind::Number: {
        // Locale-independent: the console runs with the user's LC_NUMERIC (Qt sets it).
        std::string why;
        const auto parsed = parseDecimal(text, -HUGE_VAL, HUGE_VAL, &why);
        if (!parsed) return refuse(quoteToken(text) + " " + why);
        const double v = *parsed;
        // Whole numbers stay integers in the file (200, not 200.0).
        if (v == std::floor(v) && std::abs(v) < 1e15)
            value = static_cast<long long>(v);
        else
            value = v;
        break;
    }
    case Kind::Integer:
    case Kind::Sign: {
        std::string why;
        const auto v = parseInteger(text, INT64_MIN, INT64_MAX, &why);
        if (!v) return refuse(quoteToken(text) + " " + why);
        value = *v;
        break;
    }
    case Kind::Boolean:
        if (text == "true" || text == "1")
            value = true;
        else if (text == "false" || text == "0")
            value = false;
        else
            return refuse("\"" + text + "\" is not true or false");
        break;
    case Kind::Text: value = text; break;
    case Kind::Choice: {
        if (std::find(f->choices.begin(), f->choices.end(), text) == f->choices.end()) {
            std::string list;
            for (const auto& c : f->choices)
                list += (list.empty() ? "" : ", ") + c;
            return refuse("\"" + text + "\" is not one of: " + list);
        }
        value = text;
        break;
    }
    }
    stageValue(field, value);
    return problem();
}

std::optional<CalibrationProblem> CalibrationModel::problem() const
{
    if (!inputProblems_.empty()) return inputProblems_.front();
    return problem_;
}

std::optional<CalibrationProblem> CalibrationModel::inputProblem(const std::string& field) const
{
    for (const auto& p : inputProblems_)
        if (p.field == field) return p;
    return std::nullopt;
}

void CalibrationModel::stageValue(const std::string& field, const Json& value)
{
    const auto it = std::find_if(staged_.begin(), staged_.end(), [&](const auto& s) { return s.first == field; });
    if (it != staged_.end()) staged_.erase(it);
    if (value != currentValue(field)) {
        staged_.emplace_back(field, value);
        // Keep the review list in the order of the fields.
        const auto order = [this](const std::string& f) {
            for (std::size_t i = 0; i < fields_.size(); ++i)
                if (fields_[i].field == f) return i;
            return fields_.size();
        };
        std::stable_sort(staged_.begin(), staged_.end(),
                         [&](const auto& a, const auto& b) { return order(a.first) < order(b.first); });
    }
    revalidate();
}

void CalibrationModel::unstage(const std::string& field)
{
    std::erase_if(inputProblems_, [&](const CalibrationProblem& p) { return p.field == field; });
    std::erase_if(staged_, [&](const auto& s) { return s.first == field; });
    revalidate();
}

void CalibrationModel::discard()
{
    staged_.clear();
    inputProblems_.clear();
    revalidate();
}

Json CalibrationModel::candidate() const
{
    Json c = current_;
    for (const auto& [f, v] : staged_)
        c[Json::json_pointer(jsonPointerOf(f))] = v;
    return c;
}

void CalibrationModel::revalidate()
{
    problem_.reset();
    if (staged_.empty()) return;
    if (const auto check = rig::validateRigConfig(candidate()); !check)
        problem_ = CalibrationProblem{check.error().what, check.error().why};
}

std::vector<ConfigChange> CalibrationModel::changes() const
{
    std::vector<ConfigChange> out;
    for (const auto& [f, v] : staged_)
        out.push_back({f, currentValue(f), v});
    return out;
}

Result<std::vector<ConfigChange>> CalibrationModel::save(const std::string& who,
                                                         std::chrono::system_clock::time_point when)
{
    if (!inputProblems_.empty()) {
        const CalibrationProblem& p = inputProblems_.front();
        return Error{p.field, p.reason};
    }
    const std::vector<ConfigChange> list = changes();
    if (list.empty()) return list;
    const Json next = candidate();
    if (const auto check = rig::validateRigConfig(next); !check) { // the same checks the loaders run
        problem_ = CalibrationProblem{check.error().what, check.error().why};
        return check.error();
    }
    // The file as it is now (its key order and any section the console does not edit).
    const Result<std::string> onDisk = readConfigText(path_);
    if (!onDisk) return onDisk.error();
    const Result<std::string> text = applyChangesToText(*onDisk, list, path_);
    if (!text) return text.error();
    // What is written must load to the configuration validated above.
    if (const Result<Json> written = parseJsonText(*text, path_); !written || *written != next)
        return Error{path_, "the file changed on disk since it was loaded; nothing written (reload the panel)"};
    const Status saved = saveConfigWithAudit(path_, *text, auditLines(who, isoUtc(when), path_, list)); // audited first
    if (!saved) return saved.error();
    current_ = next;
    staged_.clear();
    problem_.reset();
    return list;
}

void CalibrationModel::stageZeroing(const EncoderZeroing& zeroing)
{
    for (std::size_t m = 0; m < 4; ++m) {
        const std::string field = "master.chains[" + std::to_string(m) + "].encoder_offset_deg";
        const double deg = std::round(rad2deg(zeroing.newOffset[m]) * 1e6) / 1e6;
        stageValue(field, deg == std::floor(deg) ? Json(static_cast<long long>(deg)) : Json(deg));
    }
}

} // namespace ns::app
