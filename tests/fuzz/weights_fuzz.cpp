// libFuzzer target: the weights-file parser and codegen's C++ emitter on
// arbitrary bytes (docs/weights-format.md).
//
// Links: hbeo_codegen_lib only (codegen/weights_file.cpp, codegen/codegen.cpp;
// it brings hbeo_runtime and hbeo_kernels for the arena planner). Includes
// "weights_file.h" and "codegen.h" from codegen/. By hand, from the repository
// root, with a build folder B that has those libraries:
//   clang++-14 -g -O1 -fsanitize=fuzzer,address,undefined -std=c++17 \
//     -Icodegen -Iruntime/include -Ikernels/include tests/fuzz/weights_fuzz.cpp \
//     codegen/weights_file.cpp codegen/codegen.cpp B/runtime/libhbeo_runtime.a \
//     B/kernels/xnnpack/libhbeo_kernels_xnnpack.a B/kernels/libhbeo_kernels.a \
//     -lXNNPACK -lpthreadpool -o weights_fuzz
//   mkdir -p /tmp/wcorp && ./weights_fuzz -max_total_time=30 /tmp/wcorp tests/fuzz/corpus/weights
// (new units go to the first folder, so the committed seeds stay as they are).
// Seeds: tests/fuzz/corpus/weights/ (written by the test "fuzz seed corpus"
// in tests/codegen/weights_corrupt_test.cpp).
//
// Each input runs as given and again with its trailing CRC recomputed (else
// nearly every mutation would stop at the CRC check). Per run: parse_weights
// either refuses with a message, or accepts a file whose every tensor name
// matches the format's pattern; what it accepts must serialise and parse back
// to the same content. When the model check passes
// too, the C++ is generated in memory and must hold printable ASCII only,
// preprocessor lines only from codegen's fixed set, identifiers only from
// the format's tensor names, and class-name literals only of [A-Za-z0-9_-].
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "codegen.h"
#include "weights_file.h"

namespace {

using namespace hbeo::codegen;

[[noreturn]] void violated(const char* what, const std::string& detail) {
  std::fprintf(stderr, "weights_fuzz: %s: %s\n", what, detail.c_str());
  std::abort();
}

std::string ident_of(const std::string& tensor) {
  std::string s;
  for (char c : tensor) s.push_back(c == '.' ? '_' : c);
  return s;
}

bool ident_char(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_';
}

void check_text(const std::string& text, const std::vector<std::string>& allowed_pp) {
  std::size_t start = 0;
  while (start < text.size()) {
    std::size_t nl = text.find('\n', start);
    if (nl == std::string::npos) nl = text.size();
    const std::string line = text.substr(start, nl - start);
    for (char c : line)
      if (!(c >= 0x20 && c < 0x7F)) violated("non-printable byte in generated C++", line);
    if (!line.empty() && line.back() == '\\') violated("line continuation in generated C++", line);
    const std::size_t first = line.find_first_not_of(' ');
    if (first != std::string::npos && line[first] == '#') {
      bool ok = false;
      for (const auto& a : allowed_pp) ok = ok || line == a;
      if (!ok) violated("unexpected preprocessor line", line);
    }
    start = nl + 1;
  }
}

void check_generated(const WeightsFile& wf, const Generated& g) {
  std::vector<std::string> ids;
  for (const auto& t : wf.tensors) {
    if (!valid_tensor_name(t.name) || !known_tensor_name(t.name))
      violated("codegen emitted a tensor the format does not list", t.name);
    ids.push_back(ident_of(t.name));
  }
  check_text(g.header, {"#pragma once", "#include <cstddef>", "#include <cstdint>",
                        "#include \"hbeo/model.h\"", "#include \"hbeo/shape_library.h\""});
  check_text(g.source, {"#include \"fuzz_model.h\""});
  // Every declared array is one of the tensors, under its mapped name.
  const std::string decl = "alignas(64) extern const ";
  for (std::size_t p = g.header.find(decl); p != std::string::npos; p = g.header.find(decl, p + 1)) {
    std::size_t sp = g.header.find(' ', p + decl.size());
    std::size_t br = g.header.find('[', sp);
    if (sp == std::string::npos || br == std::string::npos) violated("malformed declaration", g.header.substr(p, 80));
    const std::string id = g.header.substr(sp + 1, br - sp - 1);
    bool known = false;
    for (const auto& x : ids) known = known || x == id;
    if (!known || id.empty()) violated("declared identifier is no tensor", id);
    for (char c : id)
      if (!ident_char(c)) violated("identifier with a non-identifier byte", id);
  }
  // Class-name literals.
  const std::string cls = "kClassNames[";
  std::size_t p = g.header.find(cls);
  if (p == std::string::npos) violated("no class names", "");
  const std::size_t end = g.header.find("};", p);
  bool in = false;
  for (std::size_t i = g.header.find('{', p); i < end; ++i) {
    const char c = g.header[i];
    if (c == '"') {
      in = !in;
    } else if (in && !(ident_char(c) || c == '-')) {
      violated("class-name literal with an unexpected byte", g.header.substr(p, end - p));
    }
  }
}

void run_one(const uint8_t* data, size_t size) {
  WeightsFile wf;
  std::string err;
  if (!parse_weights(data, size, &wf, &err)) {
    if (err.empty()) violated("refusal without a message", "");
    return;
  }
  for (const auto& t : wf.tensors)
    if (!valid_tensor_name(t.name)) violated("parser accepted a tensor name outside the pattern", t.name);

  // What the reader accepts, the writer writes, and it reads back the same.
  std::vector<uint8_t> bytes;
  if (!serialize_weights(wf, &bytes, &err)) violated("accepted file does not serialise", err);
  WeightsFile back;
  if (!parse_weights(bytes.data(), bytes.size(), &back, &err)) violated("written file does not parse", err);
  if (back.meta != wf.meta || back.tensors.size() != wf.tensors.size())
    violated("round trip changed the file", "meta or tensor count");
  for (std::size_t i = 0; i < wf.tensors.size(); ++i) {
    const Tensor &a = wf.tensors[i], &b = back.tensors[i];
    bool same = a.name == b.name && a.dtype == b.dtype && a.ndim == b.ndim && a.data == b.data;
    for (int k = 0; k < 4; ++k) same = same && a.shape[k] == b.shape[k];
    if (!same) violated("round trip changed a tensor", a.name);
  }

  Generated g;
  if (!generate_sources(wf, "fuzz", "fuzz.hbw", &g, &err)) {
    if (err.empty()) violated("codegen refusal without a message", "");
    return;
  }
  check_generated(wf, g);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  run_one(data, size);
  // Almost every mutation breaks the CRC; run the same bytes again with the
  // trailing CRC recomputed, so the checks after it (metadata, tensor table,
  // the model check, the emitter) see mutated input too.
  if (size >= kHeaderBytes + 4) {
    std::vector<uint8_t> fixed(data, data + size);
    const uint32_t crc = crc32_ieee(fixed.data(), size - 4);
    for (int i = 0; i < 4; ++i) fixed[size - 4 + i] = uint8_t(crc >> (8 * i));
    if (!std::equal(fixed.begin(), fixed.end(), data)) run_one(fixed.data(), size);
  }
  return 0;
}
