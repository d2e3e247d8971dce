# nlohmann-json (Debian: nlohmann-json3-dev, 3.11): the engine's JSON output files.
# Header-only; engine/io/json.h forward-declares the type, so only the .cpp files that build
# or read JSON values pay for the full header.
find_package(nlohmann_json 3.11 CONFIG REQUIRED)
