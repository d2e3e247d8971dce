# CLI11 2.1 (Debian libcli11-dev, header-only): the symscan CLI's option parsing (client/cli/).
find_package(CLI11 CONFIG REQUIRED)
