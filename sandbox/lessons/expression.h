// The small expression language of lessons: what a step measures ("time(form_factors)",
// "iterations_jacobi / iterations_gs") and what a lesson claims
// ("iterations_gs < 0.7 * iterations_jacobi", "slope_mc within -0.5 +- 0.1").
//
//   expression := or
//   or         := and { "or" and }
//   and        := test { "and" test }
//   test       := sum [ ("<" | "<=" | ">" | ">=" | "==" | "!=") sum ]
//               | sum "within" sum ("+-" | "±") sum        -- |a - b| <= c
//   sum        := product { ("+" | "-") product }
//   product    := unary { ("*" | "/") unary }
//   unary      := "-" unary | "not" unary | primary
//   primary    := NUMBER | 'WORD' | NAME [ "(" [ expression { "," expression } ] ")" ] | "(" expression ")"
//
// NAME is [A-Za-z_][A-Za-z0-9_]*; a bare NAME is a measured quantity, NAME(...) a function.
// Truth values are 1 and 0. A value is a number or a series (the numbers measured over the
// runs of a series step); arithmetic and comparisons take numbers, the series functions
// (slope, first, last, min, max, mean, count, at, crossing) take series.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace rad::lessons {

// A number, or a series of numbers (one per run).
struct Value {
    std::vector<double> numbers;
    bool series = false;
    static Value number(double x) { return {{x}, false}; }
    static Value of(std::vector<double> xs) { return {std::move(xs), true}; }
};

struct Node {
    enum class Kind { Number, Word, Name, Call, Negate, Not, Binary, Within };
    Kind kind = Kind::Number;
    double number = 0.0;
    std::string text;  // Word: the quoted word; Name/Call: the name; Binary: the operator
    std::vector<std::unique_ptr<Node>> args;  // Call: its arguments; Negate/Not: 1; Binary: 2; Within: 3
};

class Expression {
public:
    Expression() = default;
    // Throws rad::UserError "where: ...: what" with the column on a syntax error.
    static Expression parse(const std::string& text, const std::string& where);

    const std::string& text() const { return text_; }
    const Node* root() const { return root_.get(); }
    bool empty() const { return !root_; }

    // Evaluation. `name` gives a measured quantity; `call` is asked for every function that is
    // not one of the built-in ones (abs, sqrt, log, exp, min, max, slope, ...). Both throw
    // rad::UserError for what they do not know.
    using NameLookup = std::function<Value(const std::string& name)>;
    using CallLookup = std::function<Value(const Node& call)>;
    Value evaluate(const NameLookup& name, const CallLookup& call) const;
    double number(const NameLookup& name, const CallLookup& call) const;
    // The comparisons of the expression with their two sides evaluated, e.g.
    // "58 < 78.4 (held); 3.1 within 3 +- 0.5 (held)".
    std::string explain(const NameLookup& name, const CallLookup& call) const;

private:
    std::string text_, where_;
    std::shared_ptr<Node> root_;
};

// Every bare NAME in the expression (not function names), in order of appearance.
std::vector<std::string> namesIn(const Node& node);
// Every NAME(...) call that is not a built-in function.
std::vector<const Node*> externalCallsIn(const Node& node);
bool isBuiltinFunction(const std::string& name);
// The built-in functions with their argument counts, for error messages and the docs.
std::string builtinFunctionList();

// Least-squares fit of log y = a + b log x over the points with x > 0 and y > 0: the slope b
// (throws UserError with `what` when fewer than two points remain).
double logLogSlope(const std::vector<double>& x, const std::vector<double>& y, const std::string& what);
double logLogIntercept(const std::vector<double>& x, const std::vector<double>& y, const std::string& what);

}  // namespace rad::lessons
