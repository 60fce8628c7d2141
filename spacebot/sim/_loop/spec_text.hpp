// The text form of a spec (spec.hpp), for the standalone benchmark: spacebot.apps.bench writes the trial's
// TrialSpec with the extension's TrialSpec.to_text, bench_main.cpp reads it back, every leaf field by name.
#pragma once

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

#include "spec.hpp"

namespace spacebot
{
  // ---------------------------------------------------------------------------------------------
  // The text form: one leaf field a line, `dotted.name values...` (vectors: count first; matrices:
  // rows and columns first; numbers with 17 significant digits, so that the round trip is exact)

  template<class T, class = void>
  struct is_spec : std::false_type
  {
  };
  template<class T>
  struct is_spec<T, std::void_t<decltype(T::is_spec)>> : std::true_type
  {
  };

  /// f(dotted name, leaf field) for every leaf of spec s, depth first.
  template<class S, class F>
  void visit_leaves(S & s, F && f, const std::string & prefix = "")
  {
    std::remove_const_t<S>::visit(
      s,
      [&](const char * name, auto & value)
      {
        using V = std::remove_const_t<std::remove_reference_t<decltype(value)>>;
        if constexpr (is_spec<V>::value)
          visit_leaves(value, f, prefix + name + ".");
        else
          f(prefix + name, value);
      });
  }

  namespace text
  {
    inline void put(std::ostream & out, double x)
    {
      char buffer[32];
      std::snprintf(buffer, sizeof buffer, "%.17g", x);
      out << ' ' << buffer;
    }

    inline void write(std::ostream & out, double x)
    {
      put(out, x);
    }
    inline void write(std::ostream & out, long x)
    {
      out << ' ' << x;
    }
    inline void write(std::ostream & out, bool x)
    {
      out << ' ' << int(x);
    }
    inline void write(std::ostream & out, const std::string & x)
    {
      if (x.empty() || x.find_first_of(" \t\n") != std::string::npos)
        throw SpecError("the text form cannot hold the string '" + x + "'");
      out << ' ' << x;
    }
    inline void write(std::ostream & out, const Vec & x)
    {
      out << ' ' << x.size();
      for (Index i = 0; i < x.size(); ++i)
        put(out, x[i]);
    }
    inline void write(std::ostream & out, const Ints & x)
    {
      out << ' ' << x.size();
      for (long i : x)
        out << ' ' << i;
    }
    inline void write(std::ostream & out, const Names & x)
    {
      out << ' ' << x.size();
      for (const auto & name : x)
        write(out, name);
    }
    template<class E, std::enable_if_t<std::is_enum_v<E>, int> = 0>
    void write(std::ostream & out, E x)
    {
      out << ' ' << enum_name(x);
    }
    template<class E, std::enable_if_t<std::is_enum_v<E>, int> = 0>
    void write(std::ostream & out, const std::vector<E> & x)
    {
      out << ' ' << x.size();
      for (E e : x)
        write(out, e);
    }
    inline void write(std::ostream & out, const Mat & x)
    {
      out << ' ' << x.rows() << ' ' << x.cols();
      for (Index r = 0; r < x.rows(); ++r)
        for (Index c = 0; c < x.cols(); ++c)
          put(out, x(r, c));
    }

    /// The tokens of one line after its name.
    struct Tokens
    {
      std::string field;
      std::istringstream in;

      std::string next()
      {
        std::string token;
        if (!(in >> token))
          throw SpecError("spec field " + field + ": the line ends early");
        return token;
      }
      double number()
      {
        const std::string token = next();
        char * end = nullptr;
        const double x = std::strtod(token.c_str(), &end); // also reads inf and nan
        if (end == token.c_str() || *end != '\0')
          throw SpecError("spec field " + field + ": '" + token + "' is not a number");
        return x;
      }
      long integer()
      {
        const std::string token = next();
        char * end = nullptr;
        const long x = std::strtol(token.c_str(), &end, 10);
        if (end == token.c_str() || *end != '\0')
          throw SpecError("spec field " + field + ": '" + token + "' is not an integer");
        return x;
      }
      long count()
      {
        const long n = integer();
        if (n < 0)
          throw SpecError("spec field " + field + ": negative count");
        return n;
      }
    };

    inline void read(Tokens & t, double & x)
    {
      x = t.number();
    }
    inline void read(Tokens & t, long & x)
    {
      x = t.integer();
    }
    inline void read(Tokens & t, bool & x)
    {
      x = t.integer() != 0;
    }
    inline void read(Tokens & t, std::string & x)
    {
      x = t.next();
    }
    inline void read(Tokens & t, Vec & x)
    {
      x.resize(t.count());
      for (Index i = 0; i < x.size(); ++i)
        x[i] = t.number();
    }
    inline void read(Tokens & t, Ints & x)
    {
      x.resize(size_t(t.count()));
      for (long & i : x)
        i = t.integer();
    }
    inline void read(Tokens & t, Names & x)
    {
      x.resize(size_t(t.count()));
      for (auto & name : x)
        name = t.next();
    }
    template<class E, std::enable_if_t<std::is_enum_v<E>, int> = 0>
    void read(Tokens & t, E & x)
    {
      x = enum_value<E>(t.field, t.next());
    }
    template<class E, std::enable_if_t<std::is_enum_v<E>, int> = 0>
    void read(Tokens & t, std::vector<E> & x)
    {
      x.resize(size_t(t.count()));
      for (E & e : x)
        read(t, e);
    }
    inline void read(Tokens & t, Mat & x)
    {
      const long rows = t.count(), cols = t.count();
      x.resize(rows, cols);
      for (Index r = 0; r < rows; ++r)
        for (Index c = 0; c < cols; ++c)
          x(r, c) = t.number();
    }
  } // namespace text

  /// Spec s as text, one leaf field a line.
  template<class S>
  std::string write_text(const S & s)
  {
    std::ostringstream out;
    visit_leaves(
      s,
      [&](const std::string & name, const auto & value)
      {
        out << name;
        text::write(out, value);
        out << '\n';
      });
    return out.str();
  }

  /// The spec of write_text's text; every field must be there, once, and no other.
  template<class S>
  S read_text(const std::string & content)
  {
    std::map<std::string, std::string> lines;
    std::istringstream in(content);
    std::string line;
    while (std::getline(in, line))
    {
      const auto space = line.find(' ');
      const std::string name = line.substr(0, space);
      if (name.empty())
        continue;
      if (!lines.emplace(name, space == std::string::npos ? "" : line.substr(space + 1)).second)
        throw SpecError("spec field " + name + " is given twice");
    }
    S s;
    size_t used = 0;
    visit_leaves(
      s,
      [&](const std::string & name, auto & value)
      {
        auto it = lines.find(name);
        if (it == lines.end())
          throw SpecError("spec field " + name + " is missing");
        text::Tokens tokens{name, std::istringstream(it->second)};
        text::read(tokens, value);
        std::string extra;
        if (tokens.in >> extra)
          throw SpecError("spec field " + name + ": more values than it holds ('" + extra + "')");
        ++used;
      });
    if (used != lines.size())
    {
      std::map<std::string, bool> known;
      visit_leaves(s, [&](const std::string & name, const auto &) { known[name] = true; });
      for (const auto & entry : lines)
        if (!known.count(entry.first))
          throw SpecError("unknown spec field " + entry.first);
    }
    return s;
  }

  template<class S>
  S read_text_file(const std::string & path)
  {
    std::ifstream in(path);
    if (!in)
      throw SpecError("cannot read " + path);
    std::stringstream content;
    content << in.rdbuf();
    return read_text<S>(content.str());
  }
} // namespace spacebot
