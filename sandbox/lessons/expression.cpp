#include "lessons/expression.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <numeric>

#include "core/errors.h"

namespace rad::lessons {

namespace {

struct Token {
    enum class Kind { Number, Word, Name, Symbol, End };
    Kind kind = Kind::End;
    std::string text;
    double number = 0.0;
    std::size_t column = 0;  // 1-based
};

std::vector<Token> tokenize(const std::string& text, const std::string& where) {
    std::vector<Token> out;
    std::size_t i = 0;
    auto fail = [&](const std::string& what) {
        throw UserError(where + ": column " + std::to_string(i + 1) + ": " + what + " in \"" + text + "\"");
    };
    while (i < text.size()) {
        const unsigned char c = static_cast<unsigned char>(text[i]);
        Token t;
        t.column = i + 1;
        if (std::isspace(c)) {
            ++i;
            continue;
        }
        if (std::isdigit(c) || (c == '.' && i + 1 < text.size() && std::isdigit(static_cast<unsigned char>(text[i + 1])))) {
            const char* begin = text.c_str() + i;
            char* end = nullptr;
            t.number = std::strtod(begin, &end);
            if (end == begin) fail("a number expected");
            t.kind = Token::Kind::Number;
            t.text.assign(begin, std::size_t(end - begin));
            i += std::size_t(end - begin);
        } else if (std::isalpha(c) || c == '_') {
            const std::size_t start = i;
            while (i < text.size() && (std::isalnum(static_cast<unsigned char>(text[i])) || text[i] == '_')) ++i;
            t.kind = Token::Kind::Name;
            t.text = text.substr(start, i - start);
        } else if (c == '\'') {
            const std::size_t start = ++i;
            while (i < text.size() && text[i] != '\'') ++i;
            if (i >= text.size()) fail("a quoted word is not closed with '");
            t.kind = Token::Kind::Word;
            t.text = text.substr(start, i - start);
            ++i;
        } else if (c == 0xC2 && i + 1 < text.size() && static_cast<unsigned char>(text[i + 1]) == 0xB1) {
            t.kind = Token::Kind::Symbol;  // "±" in UTF-8
            t.text = "+-";
            i += 2;
        } else {
            const std::string two = text.substr(i, 2);
            if (two == "<=" || two == ">=" || two == "==" || two == "!=" || two == "+-") {
                t.text = two;
                i += 2;
            } else if (std::string("+-*/()<>,").find(char(c)) != std::string::npos) {
                t.text = std::string(1, char(c));
                ++i;
            } else {
                fail(std::string("unexpected character '") + char(c) + "'");
            }
            t.kind = Token::Kind::Symbol;
        }
        out.push_back(t);
    }
    Token end;
    end.column = text.size() + 1;
    out.push_back(end);
    return out;
}

class Parser {
public:
    Parser(const std::string& text, const std::string& where) : text_(text), where_(where), tokens_(tokenize(text, where)) {}

    std::unique_ptr<Node> parseAll() {
        auto node = parseOr();
        if (peek().kind != Token::Kind::End) fail("unexpected '" + peek().text + "'");
        return node;
    }

private:
    const Token& peek() const { return tokens_[at_]; }
    bool isSymbol(const char* s) const { return peek().kind == Token::Kind::Symbol && peek().text == s; }
    bool isKeyword(const char* s) const { return peek().kind == Token::Kind::Name && peek().text == s; }
    [[noreturn]] void fail(const std::string& what) const {
        throw UserError(where_ + ": column " + std::to_string(peek().column) + ": " + what + " in \"" + text_ + "\"");
    }
    void expect(const char* symbol) {
        if (!isSymbol(symbol)) fail(std::string("'") + symbol + "' expected" +
                                    (peek().kind == Token::Kind::End ? " at the end" : ", not '" + peek().text + "'"));
        ++at_;
    }
    static std::unique_ptr<Node> make(Node::Kind kind, std::string text, std::vector<std::unique_ptr<Node>> args) {
        auto node = std::make_unique<Node>();
        node->kind = kind;
        node->text = std::move(text);
        node->args = std::move(args);
        return node;
    }
    static std::vector<std::unique_ptr<Node>> list(std::unique_ptr<Node> a, std::unique_ptr<Node> b) {
        std::vector<std::unique_ptr<Node>> out;
        out.push_back(std::move(a));
        out.push_back(std::move(b));
        return out;
    }

    std::unique_ptr<Node> parseOr() {
        auto left = parseAnd();
        while (isKeyword("or")) {
            ++at_;
            left = make(Node::Kind::Binary, "or", list(std::move(left), parseAnd()));
        }
        return left;
    }
    std::unique_ptr<Node> parseAnd() {
        auto left = parseTest();
        while (isKeyword("and")) {
            ++at_;
            left = make(Node::Kind::Binary, "and", list(std::move(left), parseTest()));
        }
        return left;
    }
    std::unique_ptr<Node> parseTest() {
        auto left = parseSum();
        for (const char* op : {"<", "<=", ">", ">=", "==", "!="}) {
            if (isSymbol(op)) {
                ++at_;
                return make(Node::Kind::Binary, op, list(std::move(left), parseSum()));
            }
        }
        if (isKeyword("within")) {
            ++at_;
            auto centre = parseSum();
            if (!isSymbol("+-")) fail("'+-' (or '±') expected after \"within VALUE\"");
            ++at_;
            auto args = list(std::move(left), std::move(centre));
            args.push_back(parseSum());
            return make(Node::Kind::Within, "within", std::move(args));
        }
        return left;
    }
    std::unique_ptr<Node> parseSum() {
        auto left = parseProduct();
        while (isSymbol("+") || isSymbol("-")) {
            const std::string op = peek().text;
            ++at_;
            left = make(Node::Kind::Binary, op, list(std::move(left), parseProduct()));
        }
        return left;
    }
    std::unique_ptr<Node> parseProduct() {
        auto left = parseUnary();
        while (isSymbol("*") || isSymbol("/")) {
            const std::string op = peek().text;
            ++at_;
            left = make(Node::Kind::Binary, op, list(std::move(left), parseUnary()));
        }
        return left;
    }
    std::unique_ptr<Node> parseUnary() {
        if (isSymbol("-")) {
            ++at_;
            std::vector<std::unique_ptr<Node>> args;
            args.push_back(parseUnary());
            return make(Node::Kind::Negate, "-", std::move(args));
        }
        if (isKeyword("not")) {
            ++at_;
            std::vector<std::unique_ptr<Node>> args;
            args.push_back(parseUnary());
            return make(Node::Kind::Not, "not", std::move(args));
        }
        return parsePrimary();
    }
    std::unique_ptr<Node> parsePrimary() {
        const Token t = peek();
        if (t.kind == Token::Kind::Number) {
            ++at_;
            auto node = make(Node::Kind::Number, t.text, {});
            node->number = t.number;
            return node;
        }
        if (t.kind == Token::Kind::Word) {
            ++at_;
            return make(Node::Kind::Word, t.text, {});
        }
        if (t.kind == Token::Kind::Name) {
            for (const char* keyword : {"and", "or", "not", "within"})
                if (t.text == keyword) fail(std::string("a value expected before '") + keyword + "'");
            ++at_;
            if (!isSymbol("(")) return make(Node::Kind::Name, t.text, {});
            ++at_;
            std::vector<std::unique_ptr<Node>> args;
            if (!isSymbol(")")) {
                args.push_back(parseOr());
                while (isSymbol(",")) {
                    ++at_;
                    args.push_back(parseOr());
                }
            }
            expect(")");
            return make(Node::Kind::Call, t.text, std::move(args));
        }
        if (isSymbol("(")) {
            ++at_;
            auto inner = parseOr();
            expect(")");
            return inner;
        }
        fail(t.kind == Token::Kind::End ? "the expression ends where a value is expected"
                                        : "a value expected, not '" + t.text + "'");
    }

    const std::string& text_;
    const std::string& where_;
    std::vector<Token> tokens_;
    std::size_t at_ = 0;
};

// name -> (least, most) arguments
const std::map<std::string, std::pair<int, int>>& builtins() {
    static const std::map<std::string, std::pair<int, int>> table{
        {"abs", {1, 1}},   {"sqrt", {1, 1}},  {"log", {1, 1}},   {"exp", {1, 1}},      {"min", {1, 8}},
        {"max", {1, 8}},   {"first", {1, 1}}, {"last", {1, 1}},  {"mean", {1, 1}},     {"count", {1, 1}},
        {"at", {2, 2}},    {"slope", {2, 2}}, {"crossing", {3, 3}}, {"pow", {2, 2}}};
    return table;
}

std::string format(double x) {
    char text[32];
    std::snprintf(text, sizeof text, "%.4g", x);
    return text;
}

class Evaluator {
public:
    Evaluator(const std::string& where, const Expression::NameLookup& name, const Expression::CallLookup& call)
        : where_(where), name_(name), call_(call) {}

    Value value(const Node& n) const {
        switch (n.kind) {
            case Node::Kind::Number: return Value::number(n.number);
            case Node::Kind::Word: throw UserError(where_ + ": the word '" + n.text + "' is not a value");
            case Node::Kind::Name: return name_(n.text);
            case Node::Kind::Negate: return Value::number(-scalar(*n.args[0]));
            case Node::Kind::Not: return Value::number(scalar(*n.args[0]) != 0.0 ? 0.0 : 1.0);
            case Node::Kind::Within: {
                const double a = scalar(*n.args[0]), centre = scalar(*n.args[1]), range = scalar(*n.args[2]);
                return Value::number(std::abs(a - centre) <= range ? 1.0 : 0.0);  // |a - b| <= c
            }
            case Node::Kind::Binary: return Value::number(binary(n));
            case Node::Kind::Call: return isBuiltinFunction(n.text) ? builtin(n) : call_(n);
        }
        return Value::number(0.0);
    }

    double scalar(const Node& n) const {
        const Value v = value(n);
        if (v.series)
            throw UserError(where_ + ": " + describe(n) + " is a series of " + std::to_string(v.numbers.size()) +
                            " values; take one number of it (last, first, mean, min, max, at, slope)");
        return v.numbers.at(0);
    }

    std::vector<double> series(const Node& n) const {
        const Value v = value(n);
        return v.numbers;
    }

    std::string explain(const Node& n) const {
        if (n.kind == Node::Kind::Binary && (n.text == "and" || n.text == "or"))
            return explain(*n.args[0]) + " " + n.text + " " + explain(*n.args[1]);
        if (n.kind == Node::Kind::Within) {
            const double a = scalar(*n.args[0]), centre = scalar(*n.args[1]), range = scalar(*n.args[2]);
            return format(a) + " within " + format(centre) + " +- " + format(range) +
                   (std::abs(a - centre) <= range ? " (holds)" : " (fails)");
        }
        if (n.kind == Node::Kind::Binary && isComparison(n.text))
            return format(scalar(*n.args[0])) + " " + n.text + " " + format(scalar(*n.args[1])) +
                   (binary(n) != 0.0 ? " (holds)" : " (fails)");
        if (n.kind == Node::Kind::Not) return "not (" + explain(*n.args[0]) + ")";
        return describe(n) + " = " + format(scalar(n));
    }

private:
    static bool isComparison(const std::string& op) {
        return op == "<" || op == "<=" || op == ">" || op == ">=" || op == "==" || op == "!=";
    }

    static std::string describe(const Node& n) {
        if (n.kind == Node::Kind::Name) return n.text;
        if (n.kind == Node::Kind::Call) return n.text + "(...)";
        return "the value";
    }

    double binary(const Node& n) const {
        const std::string& op = n.text;
        if (op == "and") return scalar(*n.args[0]) != 0.0 && scalar(*n.args[1]) != 0.0 ? 1.0 : 0.0;
        if (op == "or") return scalar(*n.args[0]) != 0.0 || scalar(*n.args[1]) != 0.0 ? 1.0 : 0.0;
        const double a = scalar(*n.args[0]), b = scalar(*n.args[1]);
        if (op == "+") return a + b;
        if (op == "-") return a - b;
        if (op == "*") return a * b;
        if (op == "/") return a / b;  // inf or NaN for b = 0: a claim over it fails
        if (op == "<") return a < b ? 1.0 : 0.0;
        if (op == "<=") return a <= b ? 1.0 : 0.0;
        if (op == ">") return a > b ? 1.0 : 0.0;
        if (op == ">=") return a >= b ? 1.0 : 0.0;
        if (op == "==") return a == b ? 1.0 : 0.0;
        return a != b ? 1.0 : 0.0;  // "!="
    }

    Value builtin(const Node& n) const {
        const std::string& f = n.text;
        const auto [least, most] = builtins().at(f);
        const int count = int(n.args.size());
        if (count < least || count > most)
            throw UserError(where_ + ": " + f + "() takes " +
                            (least == most ? std::to_string(least) : std::to_string(least) + " to " + std::to_string(most)) +
                            " argument(s), not " + std::to_string(count));
        auto one = [&](std::size_t k) { return scalar(*n.args[k]); };
        if (f == "abs") return Value::number(std::abs(one(0)));
        if (f == "sqrt") return Value::number(std::sqrt(one(0)));
        if (f == "log") return Value::number(std::log(one(0)));
        if (f == "exp") return Value::number(std::exp(one(0)));
        if (f == "pow") return Value::number(std::pow(one(0), one(1)));
        if (f == "min" || f == "max") {
            std::vector<double> all;
            for (const auto& arg : n.args) {
                const std::vector<double> xs = series(*arg);
                all.insert(all.end(), xs.begin(), xs.end());
            }
            if (all.empty()) throw UserError(where_ + ": " + f + "() of an empty series");
            return Value::number(f == "min" ? *std::min_element(all.begin(), all.end())
                                            : *std::max_element(all.begin(), all.end()));
        }
        const std::vector<double> s = series(*n.args[0]);
        auto nonEmpty = [&] {
            if (s.empty()) throw UserError(where_ + ": " + f + "() of an empty series");
        };
        if (f == "count") return Value::number(double(s.size()));
        if (f == "first") return nonEmpty(), Value::number(s.front());
        if (f == "last") return nonEmpty(), Value::number(s.back());
        if (f == "mean") return nonEmpty(), Value::number(std::accumulate(s.begin(), s.end(), 0.0) / double(s.size()));
        if (f == "at") {
            const double k = one(1);
            if (!(k >= 0 && k < double(s.size()) && k == std::floor(k)))
                throw UserError(where_ + ": at(): index " + format(k) + " outside the series of " +
                                std::to_string(s.size()) + " (0-based)");
            return Value::number(s[std::size_t(k)]);
        }
        if (f == "slope") return Value::number(logLogSlope(s, series(*n.args[1]), where_ + ": slope()"));
        // crossing(x, y1, y2): the x where the power laws fitted to y1(x) and y2(x) meet:
        // log y1 = a1 + b1 log x, log y2 = a2 + b2 log x  =>  log x = (a2 - a1) / (b1 - b2).
        const std::vector<double> y1 = series(*n.args[1]), y2 = series(*n.args[2]);
        const double b1 = logLogSlope(s, y1, where_ + ": crossing()"), b2 = logLogSlope(s, y2, where_ + ": crossing()");
        const double a1 = logLogIntercept(s, y1, where_), a2 = logLogIntercept(s, y2, where_);
        return Value::number(std::exp((a2 - a1) / (b1 - b2)));
    }

    const std::string& where_;
    const Expression::NameLookup& name_;
    const Expression::CallLookup& call_;
};

void collectNames(const Node& node, std::vector<std::string>& out) {
    if (node.kind == Node::Kind::Name && std::find(out.begin(), out.end(), node.text) == out.end()) out.push_back(node.text);
    // The arguments of an external (run) function are words of that function, not quantities.
    if (node.kind == Node::Kind::Call && !isBuiltinFunction(node.text)) return;
    for (const auto& arg : node.args) collectNames(*arg, out);
}

void collectCalls(const Node& node, std::vector<const Node*>& out) {
    if (node.kind == Node::Kind::Call && !isBuiltinFunction(node.text)) {
        out.push_back(&node);
        return;
    }
    for (const auto& arg : node.args) collectCalls(*arg, out);
}

// Sums over the usable points (x > 0, y > 0) of u = log x, v = log y.
struct LogFit {
    double n = 0, su = 0, sv = 0, suu = 0, suv = 0;
    LogFit(const std::vector<double>& x, const std::vector<double>& y, const std::string& what) {
        if (x.size() != y.size())
            throw UserError(what + ": the two series differ in length (" + std::to_string(x.size()) + " and " +
                            std::to_string(y.size()) + ")");
        for (std::size_t k = 0; k < x.size(); ++k) {
            if (!(x[k] > 0 && y[k] > 0 && std::isfinite(x[k]) && std::isfinite(y[k]))) continue;
            const double u = std::log(x[k]), v = std::log(y[k]);
            n += 1, su += u, sv += v, suu += u * u, suv += u * v;
        }
        if (n < 2 || n * suu - su * su <= 0)
            throw UserError(what + ": a log-log fit needs two or more points with distinct positive x and positive y");
    }
    double slope() const { return (n * suv - su * sv) / (n * suu - su * su); }  // b = cov(u, v) / var(u)
    double intercept() const { return (sv - slope() * su) / n; }                 // a = mean v - b mean u
};

}  // namespace

bool isBuiltinFunction(const std::string& name) { return builtins().count(name) > 0; }

std::string builtinFunctionList() {
    std::string out;
    for (const auto& [name, arity] : builtins()) out += (out.empty() ? "" : ", ") + name;
    return out;
}

double logLogSlope(const std::vector<double>& x, const std::vector<double>& y, const std::string& what) {
    return LogFit(x, y, what).slope();
}

double logLogIntercept(const std::vector<double>& x, const std::vector<double>& y, const std::string& what) {
    return LogFit(x, y, what).intercept();
}

Expression Expression::parse(const std::string& text, const std::string& where) {
    Expression out;
    out.text_ = text;
    out.where_ = where;
    Parser parser(text, where);
    out.root_ = parser.parseAll();
    return out;
}

Value Expression::evaluate(const NameLookup& name, const CallLookup& call) const {
    if (!root_) throw UserError(where_ + ": empty expression");
    return Evaluator(where_, name, call).value(*root_);
}

double Expression::number(const NameLookup& name, const CallLookup& call) const {
    if (!root_) throw UserError(where_ + ": empty expression");
    return Evaluator(where_, name, call).scalar(*root_);
}

std::string Expression::explain(const NameLookup& name, const CallLookup& call) const {
    if (!root_) return "";
    return Evaluator(where_, name, call).explain(*root_);
}

std::vector<std::string> namesIn(const Node& node) {
    std::vector<std::string> out;
    collectNames(node, out);
    return out;
}

std::vector<const Node*> externalCallsIn(const Node& node) {
    std::vector<const Node*> out;
    collectCalls(node, out);
    return out;
}

}  // namespace rad::lessons
