#include "ui/engineer_pin.hpp"

#include <QDialogButtonBox>
#include <QLabel>
#include <QLineEdit>
#include <QVBoxLayout>

namespace ns::ui {

EngineerLogin::Result EngineerLogin::tryPin(const std::string& pin)
{
    if (!entry_) return Result::NoEngineerEntry;
    if (locked()) return Result::Locked;
    if (entry_->verifyPin(pin)) {
        failures_ = 0;
        return Result::Accepted;
    }
    ++failures_;
    return locked() ? Result::Locked : Result::Refused;
}

std::string EngineerLogin::message(Result r) const
{
    switch (r) {
    case Result::Accepted: return "engineer PIN accepted";
    case Result::Refused:
        return "wrong PIN, " + std::to_string(attemptsLeft()) + (attemptsLeft() == 1 ? " attempt" : " attempts") +
               " left";
    case Result::Locked:
        return "engineer login refused after " + std::to_string(kMaxAttempts) +
               " wrong PINs: the console runs in the clinician role";
    case Result::NoEngineerEntry:
        return "the configuration has no engineer entry (\"engineer\": pin_pbkdf2_sha256, salt_hex, iterations; "
               "see needlesteer set-engineer-pin): the engineer role cannot be entered";
    }
    return {};
}

PinDialog::PinDialog(QWidget* parent) : QDialog(parent)
{
    setWindowTitle(tr("Engineer login"));
    setObjectName(QStringLiteral("pinDialog"));
    auto* layout = new QVBoxLayout(this);
    layout->addWidget(new QLabel(tr("Engineer PIN:"), this));
    field_ = new QLineEdit(this);
    field_->setObjectName(QStringLiteral("pinField"));
    field_->setEchoMode(QLineEdit::Password);
    field_->setInputMethodHints(Qt::ImhDigitsOnly | Qt::ImhSensitiveData | Qt::ImhNoPredictiveText);
    field_->setAccessibleName(tr("Engineer PIN"));
    layout->addWidget(field_);
    message_ = new QLabel(this);
    message_->setObjectName(QStringLiteral("pinMessage"));
    message_->setWordWrap(true);
    message_->setStyleSheet(QStringLiteral("color: #b00020;"));
    message_->hide();
    layout->addWidget(message_);
    auto* buttons = new QDialogButtonBox(QDialogButtonBox::Ok | QDialogButtonBox::Cancel, this);
    connect(buttons, &QDialogButtonBox::accepted, this, &QDialog::accept);
    connect(buttons, &QDialogButtonBox::rejected, this, &QDialog::reject);
    layout->addWidget(buttons);
    setMinimumWidth(320);
}

QString PinDialog::pin() const
{
    return field_->text();
}

void PinDialog::setMessage(const QString& text)
{
    message_->setText(text);
    message_->setVisible(!text.isEmpty());
}

bool askEngineerPin(QWidget* parent, EngineerLogin& login, std::string& note)
{
    note.clear();
    if (!login.available()) {
        note = login.message(EngineerLogin::Result::NoEngineerEntry);
        return false;
    }
    if (login.locked()) {
        note = login.message(EngineerLogin::Result::Locked);
        return false;
    }
    PinDialog dialog(parent);
    while (dialog.exec() == QDialog::Accepted) {
        const EngineerLogin::Result r = login.tryPin(dialog.pin().toStdString());
        if (r == EngineerLogin::Result::Accepted) return true;
        note = login.message(r);
        if (r != EngineerLogin::Result::Refused) return false;
        dialog.pinField()->clear();
        dialog.setMessage(QString::fromStdString(note));
    }
    if (note.empty() || !login.locked()) note.clear(); // cancelled: no note
    return false;
}

} // namespace ns::ui
