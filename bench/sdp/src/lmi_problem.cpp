#include "scv/sdp/lmi_problem.hpp"

#include <cmath>
#include <map>
#include <stdexcept>
#include <string>
#include <tuple>
#include <utility>

namespace scv::sdp {

AffineExpr AffineExpr::variable(int index, double coefficient) {
  AffineExpr e;
  e.terms.emplace_back(index, coefficient);
  return e;
}
AffineExpr& AffineExpr::operator+=(const AffineExpr& o) {
  constant += o.constant;
  terms.insert(terms.end(), o.terms.begin(), o.terms.end());
  return *this;
}
AffineExpr& AffineExpr::operator-=(const AffineExpr& o) {
  constant -= o.constant;
  for (const auto& [v, c] : o.terms) terms.emplace_back(v, -c);
  return *this;
}
AffineExpr& AffineExpr::operator*=(double s) {
  constant *= s;
  for (auto& t : terms) t.second *= s;
  return *this;
}
double AffineExpr::evaluate(const Eigen::VectorXd& x) const {
  double v = constant;
  for (const auto& [i, c] : terms) v += c * x[i];
  return v;
}
AffineExpr operator+(AffineExpr a, const AffineExpr& b) { return a += b; }
AffineExpr operator-(AffineExpr a, const AffineExpr& b) { return a -= b; }
AffineExpr operator*(double s, AffineExpr a) { return a *= s; }

AffineMatrix::AffineMatrix(int rows, int cols) : rows_(rows), cols_(cols), data_(static_cast<size_t>(rows) * cols) {}
AffineMatrix::AffineMatrix(const Eigen::MatrixXd& m)
    : AffineMatrix(static_cast<int>(m.rows()), static_cast<int>(m.cols())) {
  for (int r = 0; r < rows_; ++r)
    for (int c = 0; c < cols_; ++c) (*this)(r, c).constant = m(r, c);
}
AffineMatrix AffineMatrix::transpose() const {
  AffineMatrix t(cols_, rows_);
  for (int r = 0; r < rows_; ++r)
    for (int c = 0; c < cols_; ++c) t(c, r) = (*this)(r, c);
  return t;
}
AffineMatrix AffineMatrix::block(int r0, int c0, int rows, int cols) const {
  if (r0 < 0 || c0 < 0 || r0 + rows > rows_ || c0 + cols > cols_) throw std::out_of_range("AffineMatrix::block");
  AffineMatrix b(rows, cols);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) b(r, c) = (*this)(r0 + r, c0 + c);
  return b;
}
Eigen::MatrixXd AffineMatrix::evaluate(const Eigen::VectorXd& x) const {
  Eigen::MatrixXd m(rows_, cols_);
  for (int r = 0; r < rows_; ++r)
    for (int c = 0; c < cols_; ++c) m(r, c) = (*this)(r, c).evaluate(x);
  return m;
}
AffineMatrix& AffineMatrix::operator+=(const AffineMatrix& o) {
  if (o.rows_ != rows_ || o.cols_ != cols_) throw std::invalid_argument("AffineMatrix +: size mismatch");
  for (size_t k = 0; k < data_.size(); ++k) data_[k] += o.data_[k];
  return *this;
}
AffineMatrix& AffineMatrix::operator-=(const AffineMatrix& o) {
  if (o.rows_ != rows_ || o.cols_ != cols_) throw std::invalid_argument("AffineMatrix -: size mismatch");
  for (size_t k = 0; k < data_.size(); ++k) data_[k] -= o.data_[k];
  return *this;
}
AffineMatrix operator+(AffineMatrix a, const AffineMatrix& b) { return a += b; }
AffineMatrix operator-(AffineMatrix a, const AffineMatrix& b) { return a -= b; }
AffineMatrix operator*(const Eigen::MatrixXd& m, const AffineMatrix& a) {
  if (m.cols() != a.rows()) throw std::invalid_argument("matrix * AffineMatrix: size mismatch");
  AffineMatrix r(static_cast<int>(m.rows()), a.cols());
  for (int i = 0; i < m.rows(); ++i)
    for (int k = 0; k < m.cols(); ++k) {
      if (m(i, k) == 0.0) continue;
      for (int j = 0; j < a.cols(); ++j) {
        AffineExpr t = a(k, j);
        t *= m(i, k);
        r(i, j) += t;
      }
    }
  return r;
}
AffineMatrix operator*(const AffineMatrix& a, const Eigen::MatrixXd& m) {
  return (m.transpose() * a.transpose()).transpose();
}
AffineMatrix operator*(double s, const AffineMatrix& a) {
  AffineMatrix r = a;
  for (int i = 0; i < r.rows(); ++i)
    for (int j = 0; j < r.cols(); ++j) r(i, j) *= s;
  return r;
}

int SymMatrixVar::index(int r, int c) const {
  if (r > c) std::swap(r, c);
  // row-major upper triangle: row r starts after sum_{k<r} (n - k) entries
  return first + r * n - r * (r - 1) / 2 + (c - r);
}
AffineMatrix SymMatrixVar::expr() const {
  AffineMatrix m(n, n);
  for (int r = 0; r < n; ++r)
    for (int c = 0; c < n; ++c) m(r, c) = AffineExpr::variable(index(r, c));
  return m;
}
Eigen::MatrixXd SymMatrixVar::value(const Eigen::VectorXd& x) const {
  Eigen::MatrixXd m(n, n);
  for (int r = 0; r < n; ++r)
    for (int c = 0; c < n; ++c) m(r, c) = x[index(r, c)];
  return m;
}
AffineMatrix MatrixVar::expr() const {
  AffineMatrix m(rows, cols);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) m(r, c) = AffineExpr::variable(index(r, c));
  return m;
}
Eigen::MatrixXd MatrixVar::value(const Eigen::VectorXd& x) const {
  Eigen::MatrixXd m(rows, cols);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) m(r, c) = x[index(r, c)];
  return m;
}

void LmiBlock::set(int r, int c, const AffineExpr& e) {
  if (r < 0 || c < 0 || r >= size_ || c >= size_)
    throw std::out_of_range("LMI '" + name_ + "': entry (" + std::to_string(r) + "," + std::to_string(c) +
                            ") outside a block of size " + std::to_string(size_));
  if (r > c) std::swap(r, c);
  entries_[{r, c}] = e;
}
void LmiBlock::setSub(int r0, int c0, const AffineMatrix& m) {
  if (r0 == c0 && m.rows() != m.cols())
    throw std::invalid_argument("LMI '" + name_ + "': non-square sub-matrix on the diagonal");
  for (int i = 0; i < m.rows(); ++i)
    for (int j = 0; j < m.cols(); ++j) {
      if (r0 == c0 && i > j) continue;  // symmetric: the upper triangle defines it
      set(r0 + i, c0 + j, m(i, j));
    }
}
void LmiBlock::setIdentity(int r0, int n, const AffineExpr& scale) {
  for (int i = 0; i < n; ++i) set(r0 + i, r0 + i, scale);
}
Eigen::MatrixXd LmiBlock::evaluate(const Eigen::VectorXd& x) const {
  Eigen::MatrixXd m = Eigen::MatrixXd::Zero(size_, size_);
  for (const auto& [rc, e] : entries_) {
    m(rc.first, rc.second) = e.evaluate(x);
    m(rc.second, rc.first) = m(rc.first, rc.second);
  }
  return m;
}

int LmiProblem::addScalar(const std::string& name) {
  names_.push_back(name);
  c_.push_back(0.0);
  return numVariables() - 1;
}
SymMatrixVar LmiProblem::addSymmetricMatrix(int n, const std::string& name) {
  SymMatrixVar v{n, numVariables()};
  for (int r = 0; r < n; ++r)
    for (int c = r; c < n; ++c) addScalar(name + "(" + std::to_string(r) + "," + std::to_string(c) + ")");
  return v;
}
MatrixVar LmiProblem::addMatrix(int rows, int cols, const std::string& name) {
  MatrixVar v{rows, cols, numVariables()};
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) addScalar(name + "(" + std::to_string(r) + "," + std::to_string(c) + ")");
  return v;
}
void LmiProblem::addObjective(const AffineExpr& e) {
  objective_offset_ += e.constant;
  for (const auto& [i, c] : e.terms) {
    if (i < 0 || i >= numVariables()) throw std::out_of_range("objective: unknown variable " + std::to_string(i));
    c_[i] += c;
  }
}
LmiBlock& LmiProblem::addLmi(int size, const std::string& name) {
  if (size < 1) throw std::invalid_argument("LMI '" + name + "': size must be >= 1");
  blocks_.emplace_back(size, name);
  return blocks_.back();
}
double LmiProblem::objective(const Eigen::VectorXd& x) const {
  double v = objective_offset_;
  for (int i = 0; i < numVariables(); ++i) v += c_[i] * x[i];
  return v;
}

SdpProblem LmiProblem::toSdp() const {
  SdpProblem p;
  const int m = numVariables();
  p.c = Eigen::Map<const Eigen::VectorXd>(c_.data(), m);
  p.F.assign(m + 1, {});
  for (size_t b = 0; b < blocks_.size(); ++b) {
    p.block_sizes.push_back(blocks_[b].size());
    for (const auto& [rc, e] : blocks_[b].entries()) {
      if (e.constant != 0.0) p.F[0].push_back({static_cast<int>(b), rc.first, rc.second, -e.constant});
      // merge repeated variables of one entry
      std::map<int, double> coef;
      for (const auto& [v, c] : e.terms) {
        if (v < 0 || v >= m)
          throw std::out_of_range("LMI '" + blocks_[b].name() + "': unknown variable " + std::to_string(v));
        coef[v] += c;
      }
      for (const auto& [v, c] : coef)
        if (c != 0.0) p.F[v + 1].push_back({static_cast<int>(b), rc.first, rc.second, c});
    }
  }
  return p;
}

ParametricSdp::ParametricSdp(SdpProblem tmpl, int num_decided)
    : tmpl_(std::move(tmpl)), m_dec_(num_decided), m_par_(tmpl_.numVariables() - num_decided) {
  if (m_dec_ < 0 || m_par_ < 0) throw std::invalid_argument("ParametricSdp: more decided variables than variables");
  std::map<std::tuple<int, int, int>, int> pos;
  auto position = [&](const SdpEntry& e) {
    auto [it, fresh] = pos.emplace(std::make_tuple(e.block, e.row, e.col), static_cast<int>(f0_pattern_.size()));
    if (fresh) f0_pattern_.push_back({e.block, e.row, e.col, 0.0});
    return it->second;
  };
  for (const SdpEntry& e : tmpl_.F[0]) f0_pattern_[position(e)].value = e.value;
  for (int s = 0; s < m_par_; ++s)
    for (const SdpEntry& e : tmpl_.F[m_dec_ + 1 + s]) f0_coefs_.push_back({position(e), s, e.value});
}

SdpProblem ParametricSdp::build(const Eigen::VectorXd& theta) const {
  if (theta.size() != m_par_)
    throw std::invalid_argument("ParametricSdp::build: " + std::to_string(theta.size()) + " parameters, expected " +
                                std::to_string(m_par_));
  std::vector<double> vals(f0_pattern_.size());
  for (size_t k = 0; k < f0_pattern_.size(); ++k) vals[k] = f0_pattern_[k].value;
  for (const ParamCoef& pc : f0_coefs_) vals[pc.position] -= theta[pc.param] * pc.value;
  SdpProblem p;
  p.block_sizes = tmpl_.block_sizes;
  p.c = tmpl_.c.head(m_dec_);
  p.F.assign(tmpl_.F.begin(), tmpl_.F.begin() + m_dec_ + 1);
  p.F[0].clear();
  for (size_t k = 0; k < f0_pattern_.size(); ++k)
    if (vals[k] != 0.0) p.F[0].push_back({f0_pattern_[k].block, f0_pattern_[k].row, f0_pattern_[k].col, vals[k]});
  return p;
}

}  // namespace scv::sdp
