#include "app/window/calibration_panel.hpp"

#include "app/console/console_controller.hpp"
#include "app/window/console_runtime.hpp"
#include "core/kinematics/rotations.hpp"

#include <QCheckBox>
#include <QComboBox>
#include <QDialogButtonBox>
#include <QGridLayout>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QLabel>
#include <QLineEdit>
#include <QPushButton>
#include <QScrollArea>
#include <QTabWidget>
#include <QTableWidget>
#include <QTimer>
#include <QVBoxLayout>

namespace ns::app {
namespace {

QString q(const std::string& s)
{
    return QString::fromStdString(s);
}

/// Which tab a group goes in.
int tabOf(const std::string& group)
{
    if (group.starts_with("Master")) return 0;
    if (group == "Slave geometry" || group == "Limits") return 1;
    if (group.starts_with("CAN")) return 3;
    return 2; // Scaling, Force sensor, Filters
}

QWidget* scrolled(QWidget* w)
{
    auto* area = new QScrollArea;
    area->setWidget(w);
    area->setWidgetResizable(true);
    area->setFrameShape(QFrame::NoFrame);
    return area;
}

/// "master.chains[1].encoder_offset_deg" -> "encoder_offset_deg".
std::string lastKey(const std::string& field)
{
    const auto dot = field.find_last_of('.');
    return dot == std::string::npos ? field : field.substr(dot + 1);
}

using PageLayouts = std::array<QVBoxLayout*, 4>;

/// The tabs' pages (Master, Slave & limits, Control, CAN), each scrolled, and their layouts.
PageLayouts addPages(QTabWidget* tabs)
{
    PageLayouts layouts{};
    const char* names[4] = {"Master", "Slave && limits", "Control", "CAN"};
    for (int i = 0; i < 4; ++i) {
        auto* page = new QWidget;
        layouts[i] = new QVBoxLayout(page);
        layouts[i]->setContentsMargins(4, 4, 4, 4);
        tabs->addTab(scrolled(page), CalibrationPanel::tr(names[i]));
    }
    return layouts;
}

/// The master chains' grid: one column per chain, one row per key (in the fields' order).
struct ChainRows {
    std::vector<std::string> keys;
    std::map<std::string, std::pair<std::string, std::string>> text; // key -> label, unit
};

ChainRows chainRowsOf(const std::vector<CalibrationField>& fields)
{
    ChainRows rows;
    for (const auto& f : fields) {
        if (!f.group.starts_with("Master chain")) continue;
        const std::string key = lastKey(f.field);
        if (!rows.text.count(key)) {
            rows.keys.push_back(key);
            rows.text[key] = {f.label, f.unit};
        }
    }
    return rows;
}

/// A group box per group, made on first use in its tab's page; its grid.
struct GroupGrids {
    const PageLayouts& pages;
    std::map<std::string, QGridLayout*> grids;

    QGridLayout* grid(const std::string& name)
    {
        auto it = grids.find(name);
        if (it != grids.end()) return it->second;
        auto* box = new QGroupBox(q(name));
        box->setObjectName(q("group " + name));
        auto* grid = new QGridLayout(box);
        grid->setHorizontalSpacing(8);
        grid->setVerticalSpacing(3);
        pages[tabOf(name)]->addWidget(box);
        grids[name] = grid;
        return grid;
    }
};

void addChainHeads(QGridLayout* grid, const ChainRows& rows)
{
    for (int c = 0; c < 4; ++c) {
        auto* h = new QLabel(CalibrationPanel::tr("Chain %1").arg(c + 1));
        h->setAlignment(Qt::AlignCenter);
        grid->addWidget(h, 0, c + 1);
    }
    for (std::size_t r = 0; r < rows.keys.size(); ++r) {
        const auto& [label, unit] = rows.text.at(rows.keys[r]);
        grid->addWidget(new QLabel(q(label)), static_cast<int>(r) + 1, 0);
        grid->addWidget(new QLabel(q(unit)), static_cast<int>(r) + 1, 5);
    }
}

void addChainEditor(QGridLayout* grid, const CalibrationField& f, const ChainRows& rows, QWidget* editor)
{
    const int chain = std::stoi(f.group.substr(std::string("Master chain ").size()));
    const int row =
        static_cast<int>(std::find(rows.keys.begin(), rows.keys.end(), lastKey(f.field)) - rows.keys.begin());
    grid->addWidget(editor, row + 1, chain);
}

/// The CAN grids: one row per bus / node, its name, then a column per kind of value.
void addCanHeads(QGridLayout* grid, bool buses)
{
    using P = CalibrationPanel;
    const QStringList heads =
        buses ? QStringList{P::tr("bus"), P::tr("interface"), P::tr("FD"), P::tr("nominal"), P::tr("data"), QString()}
              : QStringList{P::tr("node"), P::tr("id"),    P::tr("bus"), P::tr("counts"),
                            QString(),     P::tr("rated"), QString()};
    for (int c = 0; c < heads.size(); ++c)
        grid->addWidget(new QLabel(heads[c]), 0, c);
}

void addCanEditor(QGridLayout* grid, const CalibrationField& f, QWidget* editor)
{
    const bool buses = f.group == "CAN buses";
    const std::string prefix = f.field.substr(0, f.field.find(']') + 1); // can.nodes[3]
    const int row = std::stoi(prefix.substr(prefix.find('[') + 1)) + 1;
    if (!grid->itemAtPosition(row, 0)) grid->addWidget(new QLabel(q(f.label.substr(0, f.label.find(':')))), row, 0);
    const std::string key = lastKey(f.field);
    int col = 1;
    if (buses)
        col = key == "interface" ? 1 : key == "fd" ? 2 : key == "nominal_bitrate_bps" ? 3 : 4;
    else
        col = key == "id" ? 1 : key == "bus" ? 2 : key.starts_with("counts_per") ? 3 : 5;
    const int width = buses ? (col == 1   ? 96
                               : col == 2 ? 48
                                          : 80)
                            : (col == 1   ? 48
                               : col == 2 ? 60
                               : col == 3 ? 72
                                          : 52);
    editor->setMinimumWidth(width);
    editor->setMaximumWidth(width);
    grid->addWidget(editor, row, col);
    if (buses && col == 4) grid->addWidget(new QLabel(CalibrationPanel::tr("bit/s")), row, 5);
    if (!buses && (col == 3 || col == 5)) {
        std::string unit = f.unit;
        if (unit.starts_with("counts")) unit = unit.substr(6); // "/rev", "/mm" under "counts"
        grid->addWidget(new QLabel(q(unit)), row, col + 1);
    }
}

} // namespace

CalibrationReviewDialog::CalibrationReviewDialog(const std::vector<ConfigChange>& changes, const QString& configPath,
                                                 const Json& config, QWidget* parent)
    : QDialog(parent)
{
    setWindowTitle(tr("Review calibration changes"));
    setObjectName(QStringLiteral("calibrationReview"));
    auto* layout = new QVBoxLayout(this);
    auto* intro = new QLabel(tr("Save these %n change(s) to %1, log them in the audit log and restart the rig "
                                "with them?",
                                nullptr, static_cast<int>(changes.size()))
                                 .arg(configPath),
                             this);
    intro->setWordWrap(true);
    layout->addWidget(intro);
    table_ = new QTableWidget(static_cast<int>(changes.size()), 3, this);
    table_->setHorizontalHeaderLabels({tr("Field"), tr("Old"), tr("New")});
    table_->verticalHeader()->hide();
    table_->setEditTriggers(QAbstractItemView::NoEditTriggers);
    for (int r = 0; r < static_cast<int>(changes.size()); ++r) {
        const ConfigChange& c = changes[static_cast<std::size_t>(r)];
        auto* name = new QTableWidgetItem(q(displayFieldName(config, c.field)));
        name->setToolTip(QObject::tr("%1 in the file and the audit log").arg(q(c.field)));
        table_->setItem(r, 0, name);
        table_->setItem(r, 1, new QTableWidgetItem(q(CalibrationModel::valueText(c.oldValue))));
        table_->setItem(r, 2, new QTableWidgetItem(q(CalibrationModel::valueText(c.newValue))));
    }
    table_->horizontalHeader()->setSectionResizeMode(0, QHeaderView::Stretch);
    table_->resizeColumnsToContents();
    layout->addWidget(table_);
    auto* buttons = new QDialogButtonBox(this);
    buttons->addButton(tr("Save and apply"), QDialogButtonBox::AcceptRole);
    buttons->addButton(QDialogButtonBox::Cancel);
    connect(buttons, &QDialogButtonBox::accepted, this, &QDialog::accept);
    connect(buttons, &QDialogButtonBox::rejected, this, &QDialog::reject);
    layout->addWidget(buttons);
    resize(620, 320);
}

CalibrationPanel::CalibrationPanel(std::unique_ptr<CalibrationModel> model, std::string who, QWidget* parent)
    : QWidget(parent), model_(std::move(model)), who_(std::move(who))
{
    setObjectName(QStringLiteral("calibrationPanel"));
    confirm_ = [this](const std::vector<ConfigChange>& changes) {
        CalibrationReviewDialog dialog(changes, q(model_->configPath()), model_->current(), this);
        return dialog.exec() == QDialog::Accepted;
    };
    build();
    refresh();
}

CalibrationPanel::~CalibrationPanel()
{
    QObject::disconnect(polledConnection_);
}

void CalibrationPanel::setConfirmer(std::function<bool(const std::vector<ConfigChange>&)> confirm)
{
    confirm_ = std::move(confirm);
}

QWidget* CalibrationPanel::editorWidget(const std::string& field) const
{
    const auto it = editors_.find(field);
    return it == editors_.end() ? nullptr : it->second;
}

QLineEdit* CalibrationPanel::editor(const std::string& field) const
{
    return qobject_cast<QLineEdit*>(editorWidget(field));
}

QCheckBox* CalibrationPanel::checkBox(const std::string& field) const
{
    return qobject_cast<QCheckBox*>(editorWidget(field));
}

QComboBox* CalibrationPanel::comboBox(const std::string& field) const
{
    return qobject_cast<QComboBox*>(editorWidget(field));
}

QString CalibrationPanel::displayName(const std::string& field) const
{
    return q(displayFieldName(model_->current(), field));
}

QString CalibrationPanel::problemText(const CalibrationProblem& p) const
{
    return displayName(p.field) + QStringLiteral(": ") + q(displayPathsIn(model_->current(), p.reason));
}

QWidget* CalibrationPanel::makeEditor(const CalibrationField& f)
{
    const QString field = q(f.field);
    QWidget* w = nullptr;
    if (f.kind == CalibrationValueKind::Boolean) {
        auto* c = new QCheckBox;
        connect(c, &QCheckBox::toggled, this, [this, field] { stageFromEditor(field); });
        w = c;
    } else if (f.kind == CalibrationValueKind::Sign || f.kind == CalibrationValueKind::Choice) {
        auto* c = new QComboBox;
        if (f.kind == CalibrationValueKind::Sign) {
            c->addItem(QStringLiteral("+1"), QStringLiteral("1"));
            c->addItem(QStringLiteral("−1"), QStringLiteral("-1"));
        } else {
            for (const std::string& choice : f.choices)
                c->addItem(q(choice), q(choice));
        }
        c->setFocusPolicy(Qt::StrongFocus); // the wheel changes it only when focused
        connect(c, &QComboBox::activated, this, [this, field] { stageFromEditor(field); });
        w = c;
    } else {
        auto* e = new QLineEdit;
        e->setMaximumWidth(f.group.starts_with("Master chain") ? 80 : 140);
        connect(e, &QLineEdit::textEdited, this, [this, field] { stageFromEditor(field); });
        w = e;
    }
    w->setObjectName(field);
    w->setAccessibleName(displayName(f.field));
    w->setAccessibleDescription(tr("configuration field %1").arg(field));
    w->setMinimumWidth(56);
    editors_[f.field] = w;
    showValue(f.field, model_->currentValue(f.field));
    return w;
}

void CalibrationPanel::showValue(const std::string& field, const Json& value)
{
    QWidget* w = editorWidget(field);
    if (!w) return;
    const QSignalBlocker block(w);
    if (auto* c = qobject_cast<QCheckBox*>(w)) {
        c->setChecked(value.is_boolean() && value.get<bool>());
    } else if (auto* c = qobject_cast<QComboBox*>(w)) {
        const int i = c->findData(q(CalibrationModel::valueText(value)));
        if (i < 0 && !value.is_null())
            c->addItem(q(CalibrationModel::valueText(value)), q(CalibrationModel::valueText(value)));
        c->setCurrentIndex(i >= 0 ? i : c->count() - 1);
    } else if (auto* e = qobject_cast<QLineEdit*>(w)) {
        e->setText(q(CalibrationModel::valueText(value)));
    }
}

void CalibrationPanel::showSavedValues()
{
    for (const auto& [field, w] : editors_)
        showValue(field, model_->currentValue(field));
}

void CalibrationPanel::build()
{
    auto* layout = new QVBoxLayout(this);
    layout->setContentsMargins(6, 6, 6, 6);
    path_ = new QLabel(tr("Configuration: %1").arg(q(model_->configPath())), this);
    path_->setObjectName(QStringLiteral("calibrationPath"));
    path_->setWordWrap(true);
    path_->setTextInteractionFlags(Qt::TextSelectableByMouse);
    layout->addWidget(path_);

    tabs_ = new QTabWidget(this);
    tabs_->setObjectName(QStringLiteral("calibrationTabs"));
    const PageLayouts pages = addPages(tabs_);
    addFieldEditors(pages);
    addRigActions(pages);
    for (auto* l : pages)
        l->addStretch(1);
    layout->addWidget(tabs_, 1);
    addFooter(layout);
}

void CalibrationPanel::addFieldEditors(const Pages& pages)
{
    const ChainRows chainRows = chainRowsOf(model_->fields());
    GroupGrids groups{pages, {}};
    for (const auto& f : model_->fields()) {
        if (f.group.starts_with("Master chain")) {
            QGridLayout* grid = groups.grid("Master chains");
            if (grid->count() == 0) addChainHeads(grid, chainRows);
            addChainEditor(grid, f, chainRows, makeEditor(f));
        } else if (f.group == "CAN buses" || f.group == "CAN nodes") {
            QGridLayout* grid = groups.grid(f.group);
            if (grid->count() == 0) addCanHeads(grid, f.group == "CAN buses");
            addCanEditor(grid, f, makeEditor(f));
        } else {
            QGridLayout* grid = groups.grid(f.group);
            const int row = grid->rowCount();
            auto* label = new QLabel(q(f.label));
            label->setToolTip(displayName(f.field));
            grid->addWidget(label, row, 0);
            grid->addWidget(makeEditor(f), row, 1);
            grid->addWidget(new QLabel(q(f.unit)), row, 2);
            grid->setColumnStretch(0, 1);
        }
    }
}

void CalibrationPanel::addRigActions(const Pages& pages)
{
    // Master: zeroing at the mechanical home.
    zero_ = new QPushButton(tr("Zero encoders at home"));
    zero_->setObjectName(QStringLiteral("zeroEncoders"));
    zero_->setToolTip(tr("Hold the master at its mechanical home (R = I), then press: each chain's encoder offset is "
                         "computed from the measured angle and staged for review."));
    connect(zero_, &QPushButton::clicked, this, &CalibrationPanel::zeroEncodersAtHome);
    pages[0]->insertWidget(0, zero_);

    // Control: force sensor tare and its readout.
    tare_ = new QPushButton(tr("Tare force sensor"));
    tare_->setObjectName(QStringLiteral("tareForce"));
    connect(tare_, &QPushButton::clicked, this, &CalibrationPanel::tareForceSensor);
    force_ = new QLabel(tr("force: no rig running"));
    force_->setObjectName(QStringLiteral("forceReadout"));
    auto* tareRow = new QHBoxLayout;
    tareRow->addWidget(tare_);
    tareRow->addWidget(force_, 1);
    pages[2]->insertLayout(0, tareRow);
}

void CalibrationPanel::addFooter(QVBoxLayout* layout)
{
    problem_ = new QLabel(this);
    problem_->setObjectName(QStringLiteral("calibrationProblem"));
    problem_->setWordWrap(true);
    layout->addWidget(problem_);
    auto* buttons = new QHBoxLayout;
    review_ = new QPushButton(tr("Review changes…"), this);
    review_->setObjectName(QStringLiteral("reviewChanges"));
    discard_ = new QPushButton(tr("Discard"), this);
    discard_->setObjectName(QStringLiteral("discardChanges"));
    apply_ = new QPushButton(tr("Apply saved"), this);
    apply_->setObjectName(QStringLiteral("applySaved"));
    apply_->setToolTip(tr("Restart the rig with the saved configuration (refused while engaged)."));
    connect(review_, &QPushButton::clicked, this, &CalibrationPanel::reviewAndSave);
    connect(discard_, &QPushButton::clicked, this, &CalibrationPanel::discardChanges);
    connect(apply_, &QPushButton::clicked, this, &CalibrationPanel::applySaved);
    buttons->addWidget(review_);
    buttons->addWidget(discard_);
    buttons->addStretch(1);
    buttons->addWidget(apply_);
    layout->addLayout(buttons);
    status_ = new QLabel(this);
    status_->setObjectName(QStringLiteral("calibrationStatus"));
    status_->setWordWrap(true);
    layout->addWidget(status_);
}

void CalibrationPanel::refresh()
{
    const std::optional<CalibrationProblem> problem = model_->problem();
    for (auto& [field, e] : editors_) {
        const bool staged = model_->stagedValue(field).has_value();
        const bool bad = model_->inputProblem(field).has_value() || (problem && problem->field == field);
        const QString type = QString::fromLatin1(e->metaObject()->className());
        if (bad) {
            e->setStyleSheet(type + QStringLiteral(" { background: #ffd6d6; border: 1px solid #c81e1e; }"));
            e->setToolTip(problemText(problem && problem->field == field ? *problem : *model_->inputProblem(field)));
        } else if (staged) {
            e->setStyleSheet(type + QStringLiteral(" { background: #fff3b0; }"));
            e->setToolTip(tr("%1: staged; saved value %2")
                              .arg(displayName(field), q(CalibrationModel::valueText(model_->currentValue(field)))));
        } else {
            e->setStyleSheet(QString());
            e->setToolTip(displayName(field));
        }
    }
    const auto n = model_->changes().size();
    if (problem) {
        problem_->setStyleSheet(QStringLiteral("color: #b00020; font-weight: bold;"));
        problem_->setText(tr("Refused: %1").arg(problemText(*problem)));
    } else if (n > 0) {
        problem_->setStyleSheet(QStringLiteral("color: #7a5c00;"));
        problem_->setText(tr("%n staged change(s), valid, not saved", nullptr, static_cast<int>(n)));
    } else {
        problem_->setStyleSheet(QString());
        problem_->setText(tr("No staged changes."));
    }
    review_->setEnabled(n > 0 && !problem);
    discard_->setEnabled(n > 0 || problem);
    refreshActions();
}

void CalibrationPanel::refreshActions()
{
    apply_->setVisible(applyPending_);
    const bool running = runtime_ && runtime_->controller();
    const bool engaged = running && isEngaged(runtime_->controller()->snapshot().state);
    zero_->setEnabled(running && !engaged);
    tare_->setEnabled(running && !engaged);
    apply_->setEnabled(applyPending_ && running && !engaged);
}

void CalibrationPanel::setStatus(const QString& text, bool error)
{
    status_->setStyleSheet(error ? QStringLiteral("color: #b00020;") : QString());
    status_->setText(text);
}

void CalibrationPanel::setRuntime(ConsoleRuntime* runtime)
{
    runtime_ = runtime;
    if (runtime_) connect(runtime_, &ConsoleRuntime::started, this, &CalibrationPanel::connectController);
    connectController();
}

void CalibrationPanel::connectController()
{
    QObject::disconnect(polledConnection_);
    if (runtime_ && runtime_->controller())
        polledConnection_ =
            connect(runtime_->controller(), &ConsoleController::polled, this, &CalibrationPanel::onPolled);
    refresh();
}

void CalibrationPanel::onPolled()
{
    ConsoleController* c = runtime_ ? runtime_->controller() : nullptr;
    if (!c) return;
    const ControlSnapshot& s = c->snapshot();
    force_->setText(
        tr("force: raw %1 N, tared %2 N%3")
            .arg(s.sample.forceRaw, 0, 'f', 3)
            .arg(s.sample.forceFiltered, 0, 'f', 3)
            .arg(c->lastOperatorMessage().empty() ? QString() : tr("  (last: %1)").arg(q(c->lastOperatorMessage()))));
    // A save refused while engaged applies once the robot is Ready again.
    if (applyPending_ && autoApply_ && !applyQueued_ && s.state == SafetyState::Ready) {
        // Not from inside the controller's poll: the restart replaces that controller.
        applyQueued_ = true;
        QTimer::singleShot(0, this, [this] {
            applyQueued_ = false;
            applySaved();
        });
        return;
    }
    // Only the rig actions follow the loop's state; the editors' marks change with the model
    // (stage, discard, save: refresh()). Restyling every editor at display rate cost a third of the
    // idle console's GUI thread (each tooltip's name walks the configuration).
    refreshActions();
}

void CalibrationPanel::stageFromEditor(const QString& field)
{
    QWidget* w = editorWidget(field.toStdString());
    if (!w) return;
    QString text;
    if (auto* c = qobject_cast<QCheckBox*>(w))
        text = c->isChecked() ? QStringLiteral("true") : QStringLiteral("false");
    else if (auto* c = qobject_cast<QComboBox*>(w))
        text = c->currentData().toString();
    else if (auto* e = qobject_cast<QLineEdit*>(w))
        text = e->text();
    model_->stage(field.toStdString(), text.toStdString());
    refresh();
}

void CalibrationPanel::discardChanges()
{
    model_->discard();
    showSavedValues();
    setStatus(tr("Staged changes discarded."));
    refresh();
}

bool CalibrationPanel::reviewAndSave()
{
    if (const auto p = model_->problem()) {
        setStatus(tr("Not saved: %1").arg(problemText(*p)), true);
        refresh();
        return false;
    }
    const std::vector<ConfigChange> changes = model_->changes();
    if (changes.empty()) return false;
    if (!confirm_ || !confirm_(changes)) {
        setStatus(tr("Review cancelled: nothing saved (the edits stay staged)."));
        return false;
    }
    if (const auto saved = model_->save(who_); !saved) {
        setStatus(tr("Not saved: %1").arg(problemText({saved.error().what, saved.error().why})), true);
        refresh();
        return false;
    }
    showSavedValues();
    pendingChanges_.insert(pendingChanges_.end(), changes.begin(), changes.end());
    applyPending_ = true;
    emit saved(changes);
    setStatus(tr("Saved %n change(s) to %1 (previous file kept as .bak; audit log %2).", nullptr,
                 static_cast<int>(changes.size()))
                  .arg(q(model_->configPath()), q(auditLogPathFor(model_->configPath()))));
    if (runtime_ && runtime_->running())
        applySaved();
    else
        setStatus(status_->text() + tr(" The new configuration applies at the next start of the console."));
    refresh();
    return true;
}

bool CalibrationPanel::applySaved()
{
    if (!applyPending_) return true;
    if (!runtime_ || !runtime_->running()) {
        setStatus(tr("Saved; the new configuration applies at the next start of the console."));
        refresh();
        return false;
    }
    // The running configuration with the saved changes (keeps what the console set at start).
    Json next = runtime_->config();
    for (const ConfigChange& c : pendingChanges_)
        next[Json::json_pointer(jsonPointerOf(c.field))] = c.newValue;
    const bool engaged = runtime_->controller() && isEngaged(runtime_->controller()->snapshot().state);
    if (!runtime_->restart(next)) {
        // Refused while engaged: applied once the robot is Ready again. Any other failure (the
        // previous configuration runs again) waits for the engineer's "Apply saved".
        autoApply_ = engaged;
        setStatus(engaged ? tr("Saved to %1 but not applied: %2. It applies when the robot is Ready again (or at "
                               "the next start).")
                                .arg(q(model_->configPath()), q(runtime_->error()))
                          : tr("Saved to %1 but not applied: %2. Press Apply saved to try again; the next start "
                               "uses the saved file.")
                                .arg(q(model_->configPath()), q(runtime_->error())),
                  true);
        refresh();
        return false;
    }
    autoApply_ = false;
    applyPending_ = false;
    pendingChanges_.clear();
    setStatus(tr("Saved and applied: the rig restarted with the new configuration."));
    emit applied();
    refresh();
    return true;
}

bool CalibrationPanel::zeroEncodersAtHome()
{
    ConsoleController* c = runtime_ ? runtime_->controller() : nullptr;
    if (!c) {
        setStatus(tr("Zeroing needs the running rig."), true);
        return false;
    }
    if (isEngaged(c->snapshot().state)) {
        setStatus(tr("Zeroing refused: the robot is engaged."), true);
        return false;
    }
    // The running configuration's master section (the section reader's error ends here).
    const Result<MasterGeometry> running =
        configResult([&] { return MasterGeometry::fromJson(JsonReader(runtime_->config(), "").object("master")); });
    const Result<EncoderZeroing> zeroing = running
                                               ? ns::app::zeroEncodersAtHome(*running, c->snapshot().sample.masterJoint)
                                               : Result<EncoderZeroing>(running.error());
    if (!zeroing) {
        setStatus(tr("Zeroing refused: %1").arg(QString::fromStdString(zeroing.error().message())), true);
        return false;
    }
    {
        const EncoderZeroing& z = *zeroing;
        model_->stageZeroing(z);
        QStringList parts;
        for (std::size_t m = 0; m < 4; ++m) {
            const std::string field = "master.chains[" + std::to_string(m) + "].encoder_offset_deg";
            if (editorWidget(field)) showValue(field, model_->stagedValue(field).value_or(model_->currentValue(field)));
            parts << tr("chain %1 %2%3 deg")
                         .arg(m + 1)
                         .arg(rad2deg(z.correction[m]) >= 0 ? "+" : "")
                         .arg(rad2deg(z.correction[m]), 0, 'f', 3);
        }
        QString text = tr("Encoder offsets staged from the home pose: %1. Review to save.").arg(parts.join(", "));
        if (z.largestCorrection > deg2rad(10))
            text += tr(" Large correction: is the master really at its mechanical home?");
        setStatus(text, z.largestCorrection > deg2rad(10));
    }
    refresh();
    return true;
}

void CalibrationPanel::tareForceSensor()
{
    ConsoleController* c = runtime_ ? runtime_->controller() : nullptr;
    if (!c) {
        setStatus(tr("Tare needs the running rig."), true);
        return;
    }
    c->send(OperatorCommand{OperatorAction::Tare, 0, {}});
    setStatus(tr("Tare requested: the force path averages the next %1 samples as the sensor's zero.")
                  .arg(q(CalibrationModel::valueText(model_->currentValue("force.tare_samples")))));
}

} // namespace ns::app
