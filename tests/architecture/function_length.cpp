#include "tests/architecture/function_length.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <fstream>
#include <iterator>
#include <sstream>

namespace symscan::architecture {
namespace {
namespace fs = std::filesystem;

enum class TokenKind { kWord, kNumber, kLiteral, kPunct };

struct Token {
  std::string_view text;
  int line = 0;
  TokenKind kind = TokenKind::kPunct;
};

bool IsWordStart(char c) { return std::isalpha(static_cast<unsigned char>(c)) || c == '_'; }
bool IsWordChar(char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; }
bool IsDigit(char c) { return std::isdigit(static_cast<unsigned char>(c)) != 0; }

// Splits C++ source into words, numbers, literals and punctuation, dropping whitespace,
// comments and preprocessor lines. Only the punctuation the scanner looks at is joined
// (`::`, `->`, `&&`); every other character is a token of its own.
class Tokenizer {
 public:
  explicit Tokenizer(std::string_view s) : s_(s) {}

  std::vector<Token> Run() {
    while (i_ < s_.size()) {
      const char c = s_[i_];
      if (c == '\n') {
        ++line_, ++i_;
        line_start_ = true;
      } else if (std::isspace(static_cast<unsigned char>(c))) {
        ++i_;
      } else if (c == '#' && line_start_) {
        SkipDirective();
      } else {
        line_start_ = false;
        Next(c);
      }
    }
    return std::move(out_);
  }

 private:
  char At(std::size_t k) const { return k < s_.size() ? s_[k] : '\0'; }

  void Next(char c) {
    const std::size_t start = i_;
    const int line = line_;
    if (c == '/' && At(i_ + 1) == '/') {
      while (i_ < s_.size() && s_[i_] != '\n') ++i_;  // the newline ends the comment
      return;
    }
    if (c == '/' && At(i_ + 1) == '*') {
      const std::size_t end = s_.find("*/", i_ + 2);
      Advance(end == std::string_view::npos ? s_.size() : end + 2);
      return;
    }
    if (c == '"' || c == '\'') {
      SkipQuoted(c);
      Push(start, line, TokenKind::kLiteral);
      return;
    }
    if (IsWordStart(c)) {
      while (i_ < s_.size() && IsWordChar(s_[i_])) ++i_;
      const std::string_view word = s_.substr(start, i_ - start);
      if (At(i_) == '"' && (word == "R" || word == "u8R" || word == "uR" || word == "UR" || word == "LR")) {
        SkipRaw();
        Push(start, line, TokenKind::kLiteral);
        return;
      }
      Push(start, line, TokenKind::kWord);  // an encoding prefix (u8, L, ...) stays a harmless word
      return;
    }
    if (IsDigit(c) || (c == '.' && IsDigit(At(i_ + 1)))) {
      // A pp-number: digit separators (1'000) and exponent signs (1e-3, 0x1p+2) belong to it.
      ++i_;
      while (i_ < s_.size()) {
        const char d = s_[i_];
        const char prev = s_[i_ - 1];
        if (IsWordChar(d) || d == '.' || (d == '\'' && IsWordChar(At(i_ + 1))) ||
            ((d == '+' || d == '-') && (prev == 'e' || prev == 'E' || prev == 'p' || prev == 'P'))) {
          ++i_;
        } else {
          break;
        }
      }
      Push(start, line, TokenKind::kNumber);
      return;
    }
    const char d = At(i_ + 1);
    i_ += (c == ':' && d == ':') || (c == '-' && d == '>') || (c == '&' && d == '&') ? 2 : 1;
    Push(start, line, TokenKind::kPunct);
  }

  // A directive runs to the end of its line, continued by a backslash before the newline.
  void SkipDirective() {
    while (i_ < s_.size() && s_[i_] != '\n') {
      if (s_[i_] == '\\') {
        std::size_t k = i_ + 1;
        while (At(k) == '\r' || At(k) == ' ' || At(k) == '\t') ++k;
        if (At(k) == '\n') {
          Advance(k + 1);
          continue;
        }
      }
      ++i_;
    }
  }

  // A string or character literal from its opening quote; an unterminated one ends at the line.
  void SkipQuoted(char quote) {
    ++i_;
    while (i_ < s_.size() && s_[i_] != quote && s_[i_] != '\n') i_ += s_[i_] == '\\' ? 2 : 1;
    if (i_ < s_.size() && s_[i_] == quote) ++i_;
  }

  // R"delim( ... )delim" from its opening quote.
  void SkipRaw() {
    const std::size_t open = s_.find('(', i_);
    if (open == std::string_view::npos) {
      Advance(s_.size());
      return;
    }
    const std::string close = ")" + std::string(s_.substr(i_ + 1, open - i_ - 1)) + "\"";
    const std::size_t end = s_.find(close, open + 1);
    Advance(end == std::string_view::npos ? s_.size() : end + close.size());
  }

  void Advance(std::size_t to) {
    line_ += static_cast<int>(std::count(s_.begin() + static_cast<std::ptrdiff_t>(i_),
                                         s_.begin() + static_cast<std::ptrdiff_t>(to), '\n'));
    i_ = to;
  }

  void Push(std::size_t start, int line, TokenKind kind) { out_.push_back({s_.substr(start, i_ - start), line, kind}); }

  std::string_view s_;
  std::size_t i_ = 0;
  int line_ = 1;
  bool line_start_ = true;  // only whitespace since the last newline
  std::vector<Token> out_;
};

// What a `{` at namespace or class scope opens.
enum class Brace { kFunction, kScope, kOther };

// Finds the function bodies among the tokens, scope by scope.
class FunctionFinder {
 public:
  explicit FunctionFinder(const std::vector<Token>& tokens) : t_(tokens) {}

  std::vector<FunctionSpan> Run() {
    std::size_t i = 0;
    while (i < t_.size()) Scope(i, /*nested=*/false);
    return std::move(out_);
  }

 private:
  // One token of the declaration being read, with the parenthesis depth it sits at.
  struct Entry {
    std::size_t index;
    int depth;
  };

  bool Is(const Entry& e, std::string_view text) const { return t_[e.index].text == text; }

  // Reads declarations from t_[i] until the `}` that closes this scope (nested) or the end.
  void Scope(std::size_t& i, bool nested) {
    std::vector<Entry> head;  // the declaration since the last `;`, `}` or access specifier
    int depth = 0;
    while (i < t_.size()) {
      const std::string_view text = t_[i].text;
      if (t_[i].kind == TokenKind::kPunct && text == "}") {
        ++i;
        if (nested) return;
        head.clear();
        depth = 0;
      } else if (t_[i].kind == TokenKind::kPunct && text == ";" && depth == 0) {
        head.clear();
        ++i;
      } else if (t_[i].kind == TokenKind::kPunct && text == "{") {
        const Brace kind = depth > 0 ? Brace::kOther : Classify(head);
        if (kind == Brace::kScope) {
          ++i;
          Scope(i, /*nested=*/true);
          head.clear();
          continue;
        }
        const std::size_t end = PastMatchingBrace(i);
        if (kind == Brace::kFunction) {
          Record(head, end - 1);
          head.clear();
        } else {
          // An initializer or a member initializer: part of the declaration.
          head.push_back({i, depth});
          head.push_back({end - 1, depth});
        }
        i = end;
      } else if (t_[i].kind == TokenKind::kPunct && text == ":" && depth == 0 && head.size() == 1 &&
                 (Is(head[0], "public") || Is(head[0], "protected") || Is(head[0], "private"))) {
        head.clear();
        ++i;
      } else {
        if (t_[i].kind == TokenKind::kPunct && text == ")") depth = std::max(0, depth - 1);
        head.push_back({i, depth});
        if (t_[i].kind == TokenKind::kPunct && text == "(") ++depth;
        ++i;
      }
    }
  }

  std::size_t PastMatchingBrace(std::size_t open) const {
    int depth = 0;
    for (std::size_t k = open; k < t_.size(); ++k) {
      if (t_[k].kind != TokenKind::kPunct) continue;
      if (t_[k].text == "{") ++depth;
      if (t_[k].text == "}" && --depth == 0) return k + 1;
    }
    return t_.size();
  }

  Brace Classify(const std::vector<Entry>& head) const {
    if (head.empty()) return Brace::kOther;
    const auto top = [&](std::size_t k, std::string_view text) {
      return head[k].depth == 0 && t_[head[k].index].kind != TokenKind::kLiteral && Is(head[k], text);
    };
    std::ptrdiff_t first_close = -1, last_close = -1;
    bool init_list = false, assigns = false;
    for (std::size_t k = 0; k < head.size(); ++k) {
      if (top(k, ")")) {
        if (first_close < 0) first_close = static_cast<std::ptrdiff_t>(k);
        last_close = static_cast<std::ptrdiff_t>(k);
      }
      if (top(k, ":") && first_close >= 0) init_list = true;
      if (top(k, "=")) assigns = true;
    }
    if (init_list) {
      // `A::A(int x) : a_(x), b_{x} {`: after `)` or a member's `{...}` the body opens, after a
      // member's name its braced initializer does.
      return Is(head.back(), ")") || Is(head.back(), "}") ? Brace::kFunction : Brace::kOther;
    }
    if (last_close >= 0 && TrailsAParameterList(head, static_cast<std::size_t>(last_close))) return Brace::kFunction;
    if (assigns) return Brace::kOther;
    bool is_extern = false, has_literal = false;
    for (std::size_t k = 0; k < head.size(); ++k) {
      const Token& tok = t_[head[k].index];
      if (tok.kind == TokenKind::kLiteral) has_literal = true;
      if (tok.kind != TokenKind::kWord) continue;
      if (tok.text == "namespace") return Brace::kScope;
      if (tok.text == "extern") is_extern = true;
      if (tok.text == "class" || tok.text == "struct" || tok.text == "union" || tok.text == "enum") return Brace::kScope;
    }
    return is_extern && has_literal ? Brace::kScope : Brace::kOther;
  }

  // Whether the tokens after head[close] (a `)` at depth 0) may stand between a parameter list
  // and a function body, and the parentheses are no requires-expression's.
  bool TrailsAParameterList(const std::vector<Entry>& head, std::size_t close) const {
    static constexpr std::array<std::string_view, 10> kTrailers = {
        "const", "volatile", "noexcept", "override", "final", "&", "&&", "mutable", "constexpr", "consteval"};
    for (std::size_t k = close + 1; k < head.size(); ++k) {
      if (Is(head[k], "->") || Is(head[k], "requires")) break;  // a return type or constraint: anything goes
      if (std::find(kTrailers.begin(), kTrailers.end(), t_[head[k].index].text) == kTrailers.end()) return false;
    }
    std::size_t open = close;
    while (open > 0 && !(head[open].depth == 0 && Is(head[open], "("))) --open;
    if (open > 0 && (Is(head[open - 1], "requires") || Is(head[open - 1], "concept"))) return false;
    for (const Entry& e : head)
      if (Is(e, "concept")) return false;
    return true;
  }

  void Record(const std::vector<Entry>& head, std::size_t close) {
    FunctionSpan f;
    f.line = head.empty() ? t_[close].line : t_[head.front().index].line;
    f.length = t_[close].line - f.line + 1;
    // The name: the words and `::` just before the parameter list (the first top-level `(`,
    // after an operator()'s own), or back to `operator`.
    std::size_t paren = 0;
    while (paren < head.size() && !(head[paren].depth == 0 && Is(head[paren], "("))) ++paren;
    if (paren > 0 && paren + 2 < head.size() && Is(head[paren - 1], "operator") && Is(head[paren + 1], ")")) paren += 2;
    std::size_t from = paren;
    for (std::size_t k = paren; k > 0 && paren - k < 4; --k)
      if (Is(head[k - 1], "operator")) from = k - 1;
    if (from == paren && from > 0 && t_[head[from - 1].index].kind == TokenKind::kWord) --from;
    if (from > 0 && Is(head[from - 1], "~")) --from;
    while (from > 1 && Is(head[from - 1], "::") && t_[head[from - 2].index].kind == TokenKind::kWord) from -= 2;
    for (std::size_t k = from; k < paren; ++k) {
      const Token& tok = t_[head[k].index];
      if (k > from && tok.kind == TokenKind::kWord && t_[head[k - 1].index].kind == TokenKind::kWord) f.name += ' ';
      f.name += tok.text;
    }
    if (f.name.empty()) f.name = "<lambda>";
    out_.push_back(std::move(f));
  }

  const std::vector<Token>& t_;
  std::vector<FunctionSpan> out_;
};

bool IsChecked(const fs::path& p) {
  const std::string ext = p.extension().string();
  return ext == ".h" || ext == ".cpp";
}

}  // namespace

std::vector<FunctionSpan> FindFunctions(std::string_view source) {
  const std::vector<Token> tokens = Tokenizer(source).Run();
  return FunctionFinder(tokens).Run();
}

FunctionLengthReport CheckFunctionLength(const fs::path& root, const FunctionLengthOptions& options) {
  FunctionLengthReport report;
  report.max_lines = options.max_lines;
  for (const std::string& dir : options.directories) {
    std::error_code ec;
    if (!fs::is_directory(root / dir, ec)) continue;
    std::vector<fs::path> files;
    for (const auto& e : fs::recursive_directory_iterator(root / dir, ec))
      if (e.is_regular_file() && IsChecked(e.path())) files.push_back(e.path());
    std::sort(files.begin(), files.end());
    for (const fs::path& file : files) {
      std::ifstream in(file, std::ios::binary);
      const std::string source((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
      ++report.files_checked;
      for (FunctionSpan& f : FindFunctions(source)) {
        ++report.functions_checked;
        if (f.length > options.max_lines)
          report.violations.push_back({fs::relative(file, root).generic_string(), std::move(f)});
      }
    }
  }
  return report;
}

std::string Describe(const FunctionLengthReport& report) {
  std::ostringstream out;
  for (const LongFunction& v : report.violations)
    out << v.file << ":" << v.function.line << ": " << v.function.name << " is " << v.function.length << " lines (limit "
        << report.max_lines << ")\n";
  return out.str();
}

}  // namespace symscan::architecture
