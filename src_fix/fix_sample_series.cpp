/* ----------------------------------------------------------------------
   granfluct LAMMPS plugin: fix sample/series (doc in the header)
------------------------------------------------------------------------- */

#include "fix_sample_series.h"

#include "comm.h"
#include "compute.h"
#include "error.h"
#include "modify.h"
#include "update.h"
#include "utils.h"

#include "granfluct_checks.h"
#include "granfluct_format.h"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cstdint>
#include <cstring>
#include <unistd.h>

using namespace LAMMPS_NS;

// write n bytes and flush them; 0, or the errno of the call that failed (EIO if it set none),
// taken at once: a full disk is named as such ("No space left on device")
static int write_all(FILE *fp, const void *data, size_t n)
{
  errno = 0;
  if (fwrite(data, 1, n, fp) != n) return errno ? errno : EIO;
  if (fflush(fp) != 0) return errno ? errno : EIO;
  return 0;
}

// FNV-1a (64 bit) of n more bytes, continuing from h: the seal of the series, streamed
static uint64_t fnv1a(uint64_t h, const unsigned char *p, size_t n)
{
  for (size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 0x100000001b3ULL;
  return h;
}
static constexpr uint64_t FNV_START = 0xcbf29ce484222325ULL;
using namespace FixConst;

static const char *USAGE = "fix ID group sample/series N file value1 value2 ... "
                           "[mode file|append] [format text|binary] [flush M] [substeps fix-ID]";
// the first line of a binary series, up to its column count
static const char *BINARY_MAGIC = "# granfluct binary series v1, rows of ";

/* ---------------------------------------------------------------------- */

FixSampleSeries::FixSampleSeries(LAMMPS *lmp, int narg, char **arg) :
    Fix(lmp, narg, arg), fp(nullptr), flush_every(1000), nbuffered(0), row_max(0),
    last_sampled(-1), nsub(1), seal(FNV_START), nwritten(0), unsealed(false)
{
  if (narg < 6)
    error->all(FLERR, "Fix sample/series: expected at least N, a file and one value, got {} "
                      "arguments; usage: {}", narg - 3, USAGE);
  nevery = utils::inumeric(FLERR, arg[3], false, lmp);
  if (nevery < 1)
    error->all(FLERR, "Fix sample/series: N = {} is invalid, valid range is N >= 1", arg[3]);
  filename = arg[4];

  bool append = false, binary = false;
  int iarg = 5;
  while (iarg < narg) {
    const std::string a = arg[iarg];
    if (a == "mode") {
      if (iarg + 1 >= narg) error->all(FLERR, "Fix sample/series: keyword mode needs a value");
      const std::string m = arg[iarg + 1];
      if (m != "file" && m != "append")
        error->all(FLERR, "Fix sample/series: mode = {} is invalid, valid: file, append", m);
      append = (m == "append");
      iarg += 2;
    } else if (a == "format") {
      if (iarg + 1 >= narg) error->all(FLERR, "Fix sample/series: keyword format needs a value");
      const std::string m = arg[iarg + 1];
      if (m != "text" && m != "binary")
        error->all(FLERR, "Fix sample/series: format = {} is invalid, valid: text, binary", m);
      binary = (m == "binary");
      iarg += 2;
    } else if (a == "flush") {
      if (iarg + 1 >= narg) error->all(FLERR, "Fix sample/series: keyword flush needs a value");
      flush_every = utils::inumeric(FLERR, arg[iarg + 1], false, lmp);
      if (flush_every < 1)
        error->all(FLERR, "Fix sample/series: flush = {} is invalid, valid range is flush >= 1",
                   arg[iarg + 1]);
      iarg += 2;
    } else if (a == "substeps") {
      if (iarg + 1 >= narg)
        error->all(FLERR, "Fix sample/series: keyword substeps needs a value (the ID of a fix "
                          "with sub-steps)");
      source_id = arg[iarg + 1];
      iarg += 2;
    } else if (a.size() > 2 && (a.compare(0, 2, "c_") == 0 || a.compare(0, 2, "f_") == 0)) {
      Value v{a, a[0] == 'c', a.substr(2), 0, nullptr, nullptr};
      const auto open = v.id.find('[');
      if (open != std::string::npos && v.id.compare(open, std::string::npos, "[*]") == 0) {
        expand_vector(v, open);    // c_ID[*], f_ID[*]: every element, in order
        iarg += 1;
        continue;
      }
      if (open != std::string::npos) {
        const auto close = v.id.find(']', open);
        if (close != v.id.size() - 1 || close == open + 1)
          error->all(FLERR, "Fix sample/series: value {} is invalid, valid: c_ID, c_ID[I], "
                            "c_ID[*], f_ID, f_ID[I], f_ID[*]", a);
        v.index = utils::inumeric(FLERR, v.id.substr(open + 1, close - open - 1), false, lmp);
        if (v.index < 1)
          error->all(FLERR, "Fix sample/series: index of {} is invalid, valid range is I >= 1", a);
        v.id.resize(open);
      }
      if (v.id.empty())
        error->all(FLERR, "Fix sample/series: value {} names no compute or fix", a);
      values.push_back(v);
      iarg += 1;
    } else
      error->all(FLERR, "Fix sample/series: argument '{}' is unknown (valid: c_ID, c_ID[I], "
                        "f_ID, f_ID[I], mode, format, flush, substeps); usage: {}", a, USAGE);
  }
  if (values.empty())
    error->all(FLERR, "Fix sample/series: no value to sample; usage: {}", USAGE);
  // between the sub-steps of a fix only that fix's own outputs are current
  for (const auto &v : values)
    if (!source_id.empty() && (v.is_compute || v.id != source_id))
      error->all(FLERR, "Fix sample/series: value {} is invalid with substeps {}, valid are the "
                        "outputs of fix {} only (f_{}, f_{}[I]): nothing else is updated between "
                        "its sub-steps", v.name, source_id, source_id, source_id, source_id);

  restart_global = 1;
  append_row = binary ? &FixSampleSeries::append_binary_row : &FixSampleSeries::append_text_row;
  if (comm->me == 0 && binary) {
    if (append) open_binary_for_append(filename);
    if (!fp) {    // a new file, an empty one, or the start of a header (no row)
      fp = fopen(filename.c_str(), "wb");
      if (!fp)
        error->one(FLERR, "Fix sample/series: cannot open file {}: {}", filename,
                   utils::getsyserror());
      const std::string head = binary_header();
      if (const int err = write_bytes(head.data(), head.size()))
        error->one(FLERR, "Fix sample/series: cannot write to file {}: {}", filename,
                   std::strerror(err));
    }
  } else if (comm->me == 0) {
    if (append) drop_partial_row(filename);
    fp = fopen(filename.c_str(), append ? "a" : "w");
    if (!fp)
      error->one(FLERR, "Fix sample/series: cannot open file {}: {}", filename,
                 utils::getsyserror());
    // the same header whatever the sub-step count (a run of K sub-steps per LAMMPS step writes
    // the file of K times as many LAMMPS steps)
    std::string head = source_id.empty()
        ? fmt::format("# Time series of fix {} (sample/series every {} steps)\n# TimeStep", id,
                      nevery)
        : fmt::format("# Time series of fix {} (sample/series every {} sub-steps of fix {})\n"
                      "# TimeStep", id, nevery, source_id);
    for (const auto &v : values) head += " " + v.name;
    head += "\n";
    if (const int err = write_bytes(head.data(), head.size()))
      error->one(FLERR, "Fix sample/series: cannot write to file {}: {}", filename,
                 std::strerror(err));
  }
  // appending: the file's seal is read from it, against the restart file's (restart()), or,
  // without one, as it stands (init())
  unsealed = append && comm->me == 0;
  sampled.resize(values.size());
  row_max = binary ? row_bytes() : 32 * (values.size() + 1) + 2;
  row.resize(row_max);
  if (fp) buf.reserve(row_max * std::min(flush_every, 4096));
}

/* ----------------------------------------------------------------------
   c_ID[*] or f_ID[*]: one value per element of the global vector of a
   compute or fix defined before this fix (its length is known then)
------------------------------------------------------------------------- */

void FixSampleSeries::expand_vector(const Value &wild, size_t open)
{
  const std::string id = wild.id.substr(0, open);
  int n = 0, flag = 0;
  if (wild.is_compute) {
    Compute *c = modify->get_compute_by_id(id);
    if (!c)
      error->all(FLERR, "Fix sample/series: {} names no compute defined before this fix",
                 wild.name);
    flag = c->vector_flag, n = c->size_vector;
  } else {
    Fix *f = modify->get_fix_by_id(id);
    if (!f)
      error->all(FLERR, "Fix sample/series: {} names no fix defined before this fix", wild.name);
    flag = f->vector_flag, n = f->size_vector;
  }
  if (!flag || n < 1)
    error->all(FLERR, "Fix sample/series: {} is invalid: {} has no global vector", wild.name, id);
  const std::string prefix = wild.name.substr(0, 2) + id;
  for (int k = 1; k <= n; k++)
    values.push_back(Value{fmt::format("{}[{}]", prefix, k), wild.is_compute, id, k, nullptr,
                           nullptr});
}

/* ----------------------------------------------------------------------
   a run killed while its rows were being written may leave a last row cut
   short: before appending to the file, cut it back to its last full row
------------------------------------------------------------------------- */

void FixSampleSeries::drop_partial_row(const std::string &name)
{
  FILE *f = fopen(name.c_str(), "r+");
  if (!f) return;    // no file yet: appending creates it
  const std::string magic = BINARY_MAGIC;
  std::string start(magic.size(), '\0');
  start.resize(fread(&start[0], 1, start.size(), f));
  if (start == magic) {
    fclose(f);
    error->one(FLERR, "Fix sample/series: file {} is a binary series, not text: append to it "
                      "with format binary, or start it anew (mode file)", name);
  }
  fseek(f, 0, SEEK_END);
  long end = ftell(f), keep = end;
  while (keep > 0) {
    fseek(f, keep - 1, SEEK_SET);
    if (fgetc(f) == '\n') break;
    keep--;
  }
  fclose(f);
  if (keep < end && truncate(name.c_str(), keep) != 0)
    error->one(FLERR, "Fix sample/series: cannot cut the partial last row of {}: {}", name,
               utils::getsyserror());
}

/* ----------------------------------------------------------------------
   binary series: the first line names the columns; appending needs the same
   line (the same values in the same order), and cuts the bytes after the
   last whole row (a killed run); an empty file is written anew
------------------------------------------------------------------------- */

std::string FixSampleSeries::binary_header() const
{
  const uint16_t probe = 1;
  const bool little = *reinterpret_cast<const unsigned char *>(&probe) == 1;
  std::string head = fmt::format("{}{} float64 {}-endian: TimeStep", BINARY_MAGIC,
                                 values.size() + 1, little ? "little" : "big");
  for (const auto &v : values) head += " " + v.name;
  return head + "\n";
}

void FixSampleSeries::open_binary_for_append(const std::string &name)
{
  FILE *f = fopen(name.c_str(), "rb");
  if (!f) {
    if (errno == ENOENT) return;    // no file yet: the caller creates it
    error->one(FLERR, "Fix sample/series: cannot open file {}: {}", name, utils::getsyserror());
  }
  fseek(f, 0, SEEK_END);
  const long end = ftell(f);
  const std::string want = binary_header();
  std::string head(want.size(), '\0');
  rewind(f);
  head.resize(fread(&head[0], 1, head.size(), f));
  fclose(f);
  // empty, or only the start of this header (a run killed as it began): no row to keep
  if (head.size() < want.size() && want.compare(0, head.size(), head) == 0) return;
  if (head != want)
    error->one(FLERR, "Fix sample/series: file {} is not a binary series of these values (its "
                      "first line is not '{}'): cannot append to it", name,
               want.substr(0, want.size() - 1));
  const long rowbytes = (long) row_bytes();
  const long keep = (long) want.size() + (end - (long) want.size()) / rowbytes * rowbytes;
  if (keep < end && truncate(name.c_str(), keep) != 0)
    error->one(FLERR, "Fix sample/series: cannot cut the partial last row of {}: {}", name,
               utils::getsyserror());
  fp = fopen(name.c_str(), "ab");
  if (!fp)
    error->one(FLERR, "Fix sample/series: cannot open file {}: {}", name, utils::getsyserror());
}

FixSampleSeries::~FixSampleSeries()
{
  if (fp) {
    if (!buf.empty()) fwrite(buf.data(), 1, buf.size(), fp);
    fclose(fp);
  }
}

/* ---------------------------------------------------------------------- */

int FixSampleSeries::setmask()
{
  // substeps: the source calls substep_done instead
  return (source_id.empty() ? END_OF_STEP : 0) | POST_RUN;
}

void FixSampleSeries::init()
{
  GranFluct::require_units_lj(lmp, "Fix", style);
  if (unsealed) verify_prefix(0, FNV_START);    // appended to without a restart record
  if (!source_id.empty()) {
    Fix *f = modify->get_fix_by_id(source_id);
    if (!f) error->all(FLERR, "Fix sample/series: substeps fix {} does not exist", source_id);
    auto *src = dynamic_cast<GranFluct::SubstepSource *>(f);
    if (!src || src->substeps() < 1)
      error->all(FLERR, "Fix sample/series: substeps {} is invalid: fix {} (style {}) has no "
                        "sub-steps, valid is a fix dsmc with keyword density", source_id,
                 source_id, f->style);
    nsub = src->substeps();
  }
  for (auto &v : values) {
    int scalar_flag, vector_flag, size_vector;
    if (v.is_compute) {
      v.compute = modify->get_compute_by_id(v.id);
      if (!v.compute) error->all(FLERR, "Fix sample/series: compute {} does not exist", v.id);
      scalar_flag = v.compute->scalar_flag;
      vector_flag = v.compute->vector_flag;
      size_vector = v.compute->size_vector;
    } else {
      v.fix = modify->get_fix_by_id(v.id);
      if (!v.fix) error->all(FLERR, "Fix sample/series: fix {} does not exist", v.id);
      if (nevery % v.fix->global_freq)
        error->all(FLERR, "Fix sample/series: fix {} gives global values every {} steps, not at "
                          "every sample (N = {})", v.id, v.fix->global_freq, nevery);
      scalar_flag = v.fix->scalar_flag;
      vector_flag = v.fix->vector_flag;
      size_vector = v.fix->size_vector;
    }
    if (v.index == 0 && !scalar_flag)
      error->all(FLERR, "Fix sample/series: {} has no global scalar", v.name);
    if (v.index > 0 && !vector_flag)
      error->all(FLERR, "Fix sample/series: {}: it has no global vector", v.name);
    if (v.index > 0 && v.index > size_vector)    // size_vector is unset without a vector
      error->all(FLERR, "Fix sample/series: {} is invalid, valid range is 1 to {}", v.name,
                 size_vector);
  }
}

/* ---------------------------------------------------------------------- */

// the first step of a run is sampled unless it already was: by the previous run of this
// input, or (restored from the restart file) by the run this one resumes
void FixSampleSeries::setup(int)
{
  const bigint now = update->ntimestep * nsub;    // the sub-step count with substeps
  if (now % nevery == 0 && now != last_sampled) sample(now);
}

void FixSampleSeries::end_of_step()
{
  sample(update->ntimestep);
}

// sub-step k of LAMMPS step s: row (s - 1) K + k
void FixSampleSeries::substep_done(int k)
{
  const bigint now = (update->ntimestep - 1) * nsub + k;
  if (now % nevery == 0) sample(now);
}

void FixSampleSeries::sample(bigint row_step)
{
  // every rank evaluates (computes reduce over ranks), rank 0 formats and writes
  if (source_id.empty()) modify->clearstep_compute();    // substeps: no compute is sampled
  for (size_t k = 0; k < values.size(); k++) {
    Value &v = values[k];
    if (v.is_compute) {
      Compute *c = v.compute;
      if (v.index == 0) {
        if (!(c->invoked_flag & Compute::INVOKED_SCALAR)) {
          c->compute_scalar();
          c->invoked_flag |= Compute::INVOKED_SCALAR;
        }
        sampled[k] = c->scalar;
      } else {
        if (!(c->invoked_flag & Compute::INVOKED_VECTOR)) {
          c->compute_vector();
          c->invoked_flag |= Compute::INVOKED_VECTOR;
        }
        sampled[k] = c->vector[v.index - 1];
      }
    } else
      sampled[k] = (v.index == 0) ? v.fix->compute_scalar() : v.fix->compute_vector(v.index - 1);
  }
  last_sampled = row_step;
  if (source_id.empty()) modify->addstep_compute(update->ntimestep + nevery);
  if (!fp) return;
  (this->*append_row)(row_step);
  if (++nbuffered >= flush_every) flush();
}

// the row as text: the step, then the shortest decimal of each value
void FixSampleSeries::append_text_row(bigint row_step)
{
  char *p = row.data(), *const end = row.data() + row.size();
  p = std::to_chars(p, end, (long long) row_step).ptr;
  for (const double x : sampled) {
    *p++ = ' ';
    p = GranFluct::to_chars_shortest(p, end, x);    // shortest form that reads back as x
  }
  *p++ = '\n';
  buf.insert(buf.end(), row.data(), p);
}

// the row as raw doubles: the step, then the values
void FixSampleSeries::append_binary_row(bigint row_step)
{
  const double step = (double) row_step;
  const char *s = reinterpret_cast<const char *>(&step);
  const char *v = reinterpret_cast<const char *>(sampled.data());
  buf.insert(buf.end(), s, s + sizeof(double));
  buf.insert(buf.end(), v, v + sizeof(double) * sampled.size());
}

// whole rows only, so that the file never ends inside a row unless a write is cut
void FixSampleSeries::flush()
{
  if (fp && !buf.empty()) {
    if (const int err = write_bytes(buf.data(), buf.size()))
      error->one(FLERR, "Fix sample/series: cannot write to file {}: {}", filename,
                 std::strerror(err));
  }
  buf.clear();
  nbuffered = 0;
}

void FixSampleSeries::post_run()
{
  flush();
}

/* ----------------------------------------------------------------------
   restart files: the series is flushed first, so that every row up to the
   restart step is on disk when a run can be resumed from it; the step of
   the last row is kept, so that the resumed run does not write it again
------------------------------------------------------------------------- */

int FixSampleSeries::write_bytes(const void *data, size_t n)
{
  const int err = write_all(fp, data, n);
  if (!err) {
    seal = fnv1a(seal, static_cast<const unsigned char *>(data), n);
    nwritten += n;
  }
  return err;
}

/* ----------------------------------------------------------------------
   the seal of the file: its length and the FNV-1a hash of all of its bytes,
   streamed as they are written, and kept in each restart file with the step
   of the last row.  A resume first reads the file it appends to: its first
   bytes must be those the restart file saw (else the file was changed since,
   and the run stops naming it), and the rest (rows after the restart step,
   superseded by the resumed ones) continue the seal.
------------------------------------------------------------------------- */

void FixSampleSeries::write_restart(FILE *rfp)
{
  flush();
  const double list[4] = {(double) last_sampled, (double) nwritten,
                          (double) (uint32_t) (seal >> 32), (double) (uint32_t) seal};
  GranFluct::write_record(lmp, rfp, RESTART_LAYOUT, list, 4);
}

void FixSampleSeries::restart(char *rbuf)
{
  double list[4];
  GranFluct::read_record(lmp, rbuf, style, RESTART_LAYOUT, list, 4);
  last_sampled = (bigint) list[0];
  // appending: the file must start as the restart file saw it (a new file has nothing to check)
  if (unsealed)
    verify_prefix((uint64_t) list[1], ((uint64_t) list[2] << 32) | (uint64_t) list[3]);
}

void FixSampleSeries::verify_prefix(uint64_t length, uint64_t expected)
{
  if (fp) fflush(fp);
  FILE *f = fopen(filename.c_str(), "rb");
  if (!f) error->one(FLERR, "Fix sample/series: cannot read file {} to resume it: {}", filename,
                     utils::getsyserror());
  std::vector<unsigned char> chunk(1 << 20);
  uint64_t h = FNV_START, n = 0, at_restart = 0;
  bool reached = length == 0;
  if (reached) at_restart = h;
  size_t got;
  while ((got = fread(chunk.data(), 1, chunk.size(), f)) > 0) {
    if (!reached && n + got >= length) {    // the restart's length falls in this chunk
      const size_t k = (size_t) (length - n);
      at_restart = fnv1a(h, chunk.data(), k);
      reached = true;
    }
    h = fnv1a(h, chunk.data(), got);
    n += got;
  }
  const bool bad = ferror(f) != 0;
  fclose(f);
  if (bad)
    error->one(FLERR, "Fix sample/series: cannot read file {} to resume it", filename);
  if (!reached)
    error->one(FLERR, "Fix sample/series: {} was changed after the restart file was written: "
                      "it holds {} bytes, the restart file saw {}", filename, n, length);
  if (at_restart != expected)
    error->one(FLERR, "Fix sample/series: {} was changed after the restart file was written: "
                      "its first {} bytes are not those written then", filename, length);
  seal = h;
  nwritten = n;
  unsealed = false;
}
