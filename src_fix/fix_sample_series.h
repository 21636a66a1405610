/* -*- c++ -*- ----------------------------------------------------------
   granfluct LAMMPS plugin

   fix ID group-ID sample/series N file value1 value2 ... keyword value ...

     N = sample every N steps (>= 1), at the steps that are multiples of N
         (and at the first step of a run, if a multiple of N not sampled yet)
     file = the text file the samples go to
     value = c_ID, c_ID[I], f_ID or f_ID[I]: a global scalar, or element I
             (1-based) of a global vector, of a compute or a fix; c_ID[*] or
             f_ID[*]: every element of the vector of a compute or fix defined
             before this fix, in order (named c_ID[1], c_ID[2], ...)
     keyword = mode, format, flush or substeps
       mode value = file | append   (default file: truncate; append: add to
                    the end, as after a restart)
       format value = text | binary (default text): binary writes one text
                    line, "# granfluct binary series v1, rows of C float64
                    little-endian: TimeStep value1 ...", then rows of C raw
                    doubles (the step, exact below 2^53, then the values), no
                    further header on append (whose header must be the same);
                    the same numbers at ~1/5 of the cost of a text row
       flush value = M >= 1         (default 1000): rows are written (whole
                    rows, flushed) every M samples, at the end of each run,
                    and whenever a restart file is written, so that a run
                    resumed from its restart file never misses a row; in
                    append mode a partial last row (a killed run) is cut first
                    (binary: the bytes after the last whole row)
       substeps value = ID of a fix that sub-steps (fix dsmc ... substeps K,
                    granfluct_substeps.h): sample after every N-th of its
                    sub-steps instead of every N-th LAMMPS step, K rows per
                    LAMMPS step when N = 1; a row's step is the sub-step
                    count (s - 1) K + k (sub-step k of LAMMPS step s), the
                    step of the same row in a run of K times as many LAMMPS
                    steps of 1/K the length.  Every value must then be an
                    output of that fix (f_ID, f_ID[I]): nothing else is
                    updated between its sub-steps

   A time series without averaging (format text): what "fix ave/time N 1 N ... file F
   format ' %.17g'" writes (the same two comment lines, then one row per
   sample: the step and the values), at a fraction of its cost.  Each value
   is written with the shortest decimal form that reads back as the same
   double (std::to_chars), and rows go through a buffer instead of one
   flushed write per row: for a DSMC system sampled at every step the series
   of fix ave/time cost as much as the collisions.

   Output: none (the file).  Restart: the step of the last row (restart files
   flush the series first; a run resumed from one does not repeat its row)
   and the seal of the file then: its length and the FNV-1a (64 bit) hash of
   all of its bytes, streamed as they are written.  In append mode the file
   is read first: its first bytes must be those the restart file saw, else
   the run stops ("series.dat was changed after the restart file was
   written"), and the rest continue the seal.  Record: layout 2, the header
   of granfluct_checks.h, 4 doubles (that step, a sub-step count with
   substeps; the length; the hash's high and low 32 bits).
   Units lj only.
------------------------------------------------------------------------- */

#ifdef FIX_CLASS
// clang-format off
FixStyle(sample/series,FixSampleSeries);
// clang-format on
#else

#ifndef GRANFLUCT_FIX_SAMPLE_SERIES_H
#define GRANFLUCT_FIX_SAMPLE_SERIES_H

#include "fix.h"

#include "granfluct_substeps.h"

#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

namespace LAMMPS_NS {

class FixSampleSeries : public Fix, public GranFluct::SubstepObserver {
 public:
  static constexpr int RESTART_LAYOUT = 2;    // bump when the restart record changes
  FixSampleSeries(class LAMMPS *, int, char **);
  ~FixSampleSeries() override;
  int setmask() override;
  void init() override;
  void setup(int) override;
  void end_of_step() override;
  void post_run() override;
  void write_restart(FILE *) override;
  void restart(char *) override;
  const std::string &substep_source() const override { return source_id; }
  void substep_done(int) override;

 private:
  struct Value {
    std::string name;    // as given: c_ID, c_ID[I], f_ID, f_ID[I]
    bool is_compute;     // else a fix
    std::string id;
    int index;          // 0: the global scalar, I >= 1: element I of the global vector
    class Compute *compute;
    class Fix *fix;
  };
  std::vector<Value> values;
  void expand_vector(const Value &wild, size_t open);
  std::string filename;
  FILE *fp;
  int flush_every;
  bigint nbuffered;       // rows in buf
  size_t row_max;         // the longest row a sample can write
  bigint last_sampled;    // step of the last row (-1: none yet; kept in restart files)
  std::vector<double> sampled;    // the values of the current sample
  std::vector<char> buf;          // rank 0: rows not yet written
  std::vector<char> row;          // the row being written
  std::string source_id;          // substeps: the fix whose sub-steps are sampled ("": none)
  bigint nsub;                    // its sub-steps per LAMMPS step (1 without substeps)
  uint64_t seal;                  // rank 0: FNV-1a of every byte of the file (streamed)
  uint64_t nwritten;              // rank 0: the file's length as written
  bool unsealed;                  // rank 0: appending, the file's seal not read yet

  std::string binary_header() const;
  void sample(bigint row_step);
  void (FixSampleSeries::*append_row)(bigint);    // the format's: text or binary
  void append_text_row(bigint row_step);
  void append_binary_row(bigint row_step);
  void flush();
  int write_bytes(const void *, size_t);
  void verify_prefix(uint64_t length, uint64_t expected);
  void drop_partial_row(const std::string &);
  void open_binary_for_append(const std::string &);
  size_t row_bytes() const { return sizeof(double) * (values.size() + 1); }
};

}    // namespace LAMMPS_NS

#endif
#endif
