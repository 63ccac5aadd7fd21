#pragma once
// The error the session files throw at the edges (open, create, read, export): says which file
// and what is wrong with it in plain words.
#include <stdexcept>
#include <string>

namespace ns {

class SessionError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

} // namespace ns
