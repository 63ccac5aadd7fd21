#pragma once
// Entering the engineer role: the PIN checked against the configuration's "engineer" entry
// (PBKDF2-HMAC-SHA256, constant-time compare; core/config/engineer_config), at most
// kMaxAttempts wrong PINs before the console stays with the clinician, and the PIN dialog
// (a password field). A configuration without an engineer entry cannot enter the role.
#include "core/config/engineer_config.hpp"

#include <QDialog>
#include <optional>
#include <string>

class QLabel;
class QLineEdit;

namespace ns::ui {

class EngineerLogin {
public:
    static constexpr int kMaxAttempts = 3;

    enum class Result { Accepted, Refused, Locked, NoEngineerEntry };

    /// `entry`: the configuration's "engineer" entry (EngineerConfig::fromRoot); none: the role
    /// cannot be entered.
    explicit EngineerLogin(std::optional<EngineerConfig> entry) : entry_(std::move(entry)) {}

    bool available() const { return entry_.has_value(); }
    /// One attempt. Refused counts; the kMaxAttempts-th wrong PIN locks (until reset()).
    Result tryPin(const std::string& pin);
    int attemptsLeft() const { return kMaxAttempts - failures_; }
    bool locked() const { return failures_ >= kMaxAttempts; }
    void reset() { failures_ = 0; }
    /// Plain words for a result ("wrong PIN, 2 attempts left", ...).
    std::string message(Result r) const;

private:
    std::optional<EngineerConfig> entry_;
    int failures_ = 0;
};

/// The PIN prompt: a password field, the reason of the last refusal, OK / Cancel.
class PinDialog : public QDialog {
    Q_OBJECT
public:
    explicit PinDialog(QWidget* parent = nullptr);
    QString pin() const;
    void setMessage(const QString& text);
    QLineEdit* pinField() const { return field_; }

private:
    QLineEdit* field_ = nullptr;
    QLabel* message_ = nullptr;
};

/// Asks for the PIN in a PinDialog until it is accepted, cancelled, or the login locks.
/// True when accepted; `note` gets the reason otherwise ("" when cancelled).
bool askEngineerPin(QWidget* parent, EngineerLogin& login, std::string& note);

} // namespace ns::ui
