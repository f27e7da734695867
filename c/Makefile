# syntrack C library: `make -C c` builds the static libraries (double and float) and the test
# runners; `make -C c test` replays the golden vectors and runs the unit tests (tests/*.c: misuse,
# heading sweep, reference generators) in both builds, gcc and clang when present, each also
# under ASan and UBSan, and prints "N passed, N failed". Embedded checks: `cortex-m4f` (size,
# stack), `qemu-arm` (the float tests on 32-bit ARM Linux); `bench` times syn_step.

CC       ?= cc
CLANG    ?= clang
WARN     := -std=c99 -Wall -Wextra -Wpedantic -Wconversion -Werror
# -ffp-contract=off: no fused multiply-add, the simulator's rounding (numba contracts nothing)
CFLAGS   ?= -O2
ALLFLAGS := $(WARN) $(CFLAGS) -ffp-contract=off -Iinclude
SRCS     := src/syn_controller.c src/syn_config.c src/syn_reference.c src/syn_table.c
HDRS     := include/syntrack.h include/syntrack_kinds.h include/syntrack_table.h src/syn_math.h src/syn_internal.h \
            src/syn_angle.h src/syn_command.h src/syn_dynamics.h src/syn_laws.h
# the unit tests (tests/*.c but the runner), each built and run in every build; the float
# build's heading test wraps the trigonometric calls to see their arguments
UNITS    := misuse heading reference
TRIG_WRAP := -Wl,--wrap=sinf,--wrap=cosf,--wrap=tanf,--wrap=sincosf
# the sanitizer builds: ASan and UBSan, any finding fatal
SANITIZE := -O1 -g -fno-omit-frame-pointer -fsanitize=address,undefined -fno-sanitize-recover=all
VECTORS  := $(sort $(wildcard tests/vectors/*.txt))
B        := build

.PHONY: all test shared cortex-m4f qemu-arm bench vectors tables clean

all: $(B)/double/libsyntrack.a $(B)/float/libsyntrack.a $(B)/double/runner $(B)/float/runner

# $(1): build folder, $(2): compiler, $(3): extra flags, $(4): the name of the heading test's extra link flags
define build_rules
$(B)/$(1)/%.o: src/%.c $(HDRS)
	@mkdir -p $(B)/$(1)
	$(2) $(ALLFLAGS) $(3) -c $$< -o $$@
$(B)/$(1)/libsyntrack.a: $(patsubst src/%.c,$(B)/$(1)/%.o,$(SRCS))
	$(AR) rcs $$@ $$^
$(B)/$(1)/runner: tests/runner.c $(B)/$(1)/libsyntrack.a
	$(2) $(ALLFLAGS) $(3) tests/runner.c $(B)/$(1)/libsyntrack.a -lm -o $$@
$(B)/$(1)/%: tests/%.c tests/check.h $(B)/$(1)/libsyntrack.a
	$(2) $(ALLFLAGS) $(3) $$< $(B)/$(1)/libsyntrack.a -lm $$(if $$(filter heading,$$*),$$($(4))) \
	  -o $$@
$(1)-units: $(addprefix $(B)/$(1)/,runner $(UNITS))
.PHONY: $(1)-units
endef
$(eval $(call build_rules,double,$(CC),,))
$(eval $(call build_rules,float,$(CC),-DSYN_REAL=float,TRIG_WRAP))
$(eval $(call build_rules,clang-double,$(CLANG),,))
$(eval $(call build_rules,clang-float,$(CLANG),-DSYN_REAL=float,TRIG_WRAP))
$(eval $(call build_rules,asan-double,$(CC),$(SANITIZE),))
$(eval $(call build_rules,asan-float,$(CC),$(SANITIZE) -DSYN_REAL=float,TRIG_WRAP))
$(eval $(call build_rules,clang-asan-double,$(CLANG),$(SANITIZE),))
$(eval $(call build_rules,clang-asan-float,$(CLANG),$(SANITIZE) -DSYN_REAL=float,TRIG_WRAP))
# the paper's kind alone (-DSYN_KINDS_ENABLED, as a firmware builds it), float, sanitized: the
# misuse test (the other kinds refused)
ONLY_PAPER := -DSYN_KINDS_ENABLED='SYN_KIND_BIT(SYN_KIND_SYNERGETIC)'
$(eval $(call build_rules,asan-float-paper-only,$(CC),$(SANITIZE) -DSYN_REAL=float $(ONLY_PAPER),))

# Every build runs the golden vectors (the runner) and the unit tests; each prints its own
# "N passed, N failed", this target adds them up. The asan builds are the same programs under
# AddressSanitizer and UndefinedBehaviorSanitizer (gcc, and clang when present): a finding
# stops the program, which then fails.
test: double-units float-units asan-double-units asan-float-units cpp-test \
      $(B)/asan-float-paper-only/misuse
	@set -e; builds="double float asan-double asan-float"; \
	if command -v $(CLANG) >/dev/null 2>&1; then \
	  $(MAKE) --no-print-directory clang-double-units clang-float-units >/dev/null; \
	  builds="$$builds clang-double clang-float"; \
	  if echo 'int main(void) { return 0; }' | $(CLANG) -fsanitize=address,undefined -x c - \
	       -o $(B)/sanitizer-probe >/dev/null 2>&1; then \
	    $(MAKE) --no-print-directory clang-asan-double-units clang-asan-float-units >/dev/null; \
	    builds="$$builds clang-asan-double clang-asan-float"; \
	  else echo "($(CLANG) cannot link the sanitizers (libclang-rt): its asan builds are left out)"; fi; \
	else echo "($(CLANG) not found: the clang builds are left out)"; fi; \
	p=0; f=0; for b in $$builds; do \
	  echo "== $$b"; \
	  for t in runner $(UNITS); do \
	    if [ $$t = runner ]; then args="$(VECTORS)"; else args=""; fi; \
	    if $(B)/$$b/$$t $$args > $(B)/$$b/$$t.log 2>&1; then rc=0; else rc=$$?; fi; \
	    grep -E '^FAIL|runtime error|Sanitizer|^SUMMARY' $(B)/$$b/$$t.log || true; \
	    last=$$(tail -1 $(B)/$$b/$$t.log); \
	    case "$$last" in *" passed, "*" failed") \
	      p=$$((p + $$(echo "$$last" | cut -d' ' -f1))); \
	      f=$$((f + $$(echo "$$last" | cut -d' ' -f3)));; \
	      *) echo "FAIL $$b/$$t: stopped (exit $$rc) before its count"; f=$$((f + 1));; esac; \
	    if [ $$rc -ne 0 ] && [ "$$f" -eq 0 ]; then f=1; fi; \
	  done; \
	done; \
	echo "== asan-float-paper-only (misuse)"; \
	if $(B)/asan-float-paper-only/misuse > $(B)/asan-float-paper-only/misuse.log 2>&1; then \
	  p=$$((p + $$(tail -1 $(B)/asan-float-paper-only/misuse.log | cut -d' ' -f1))); \
	else grep -E '^FAIL|runtime error|Sanitizer|passed, ' $(B)/asan-float-paper-only/misuse.log \
	  || true; f=$$((f + 1)); fi; \
	echo "$$p passed, $$f failed"; test $$f -eq 0

# Shared libraries for the software-in-the-loop binding (syntrack.deploy.binding).
shared: $(B)/double/libsyntrack.so $(B)/float/libsyntrack.so
$(B)/double/libsyntrack.so: $(SRCS) $(HDRS)
	@mkdir -p $(B)/double
	$(CC) $(ALLFLAGS) -fPIC -shared $(SRCS) -lm -o $@
$(B)/float/libsyntrack.so: $(SRCS) $(HDRS)
	@mkdir -p $(B)/float
	$(CC) $(ALLFLAGS) -DSYN_REAL=float -fPIC -shared $(SRCS) -lm -o $@

# Cortex-M4F, float build: code size of the controller (syn_controller.o + syn_config.o, and
# what a firmware image grows by with it, libm included) and the stack: every function's
# (-fstack-usage) and syn_step's worst case over its call graph (tools/m4_report.py).
ARM_EABI  ?= arm-none-eabi-
M4_CPU    := -mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard
M4_ARCH   := $(M4_CPU) -O2 -ffunction-sections -fdata-sections
M4_KINDS  := SYN_KIND_KINEMATIC SYN_KIND_SYNERGETIC SYN_KIND_PI SYN_KIND_COMPUTED_TORQUE \
             SYN_KIND_SMC SYN_KIND_SYNERGETIC_INTEGRAL SYN_KIND_SYNERGETIC_BOUNDED
M4_FLAGS  := $(M4_ARCH) -fstack-usage
cortex-m4f:
	@mkdir -p $(B)/m4
	@for s in $(SRCS); do \
	  $(ARM_EABI)gcc $(WARN) -ffp-contract=off -Iinclude -DSYN_REAL=float $(M4_FLAGS) \
	    -c $$s -o $(B)/m4/$$(basename $$s .c).o || exit 1; done
	@echo "== code size, arm-none-eabi-size (bytes; text is what goes to flash)"
	@$(ARM_EABI)size $(B)/m4/syn_controller.o $(B)/m4/syn_config.o $(B)/m4/syn_reference.o
	@$(ARM_EABI)size -t $(B)/m4/syn_controller.o $(B)/m4/syn_config.o | tail -1 | \
	  awk '{print "controller (syn_controller.o + syn_config.o): " $$1 + $$2 " bytes of flash"}'
	@echo "== stack per function, -fstack-usage (bytes)"
	@cat $(B)/m4/*.su | sed 's/^[^:]*:[0-9]*:[0-9]*://' | sort -t'	' -k2 -n -r
	@echo "== firmware images (bench/m4_image.c, newlib nano, --gc-sections), with and without"
	@for with in "" "-DWITH_SYN"; do \
	  $(ARM_EABI)gcc -std=c99 -ffp-contract=off -Iinclude -DSYN_REAL=float $(M4_ARCH) $$with \
	    --specs=nano.specs --specs=nosys.specs -Wl,--gc-sections bench/m4_image.c \
	    $(SRCS) -lm -o $(B)/m4/image$$with.elf || exit 1; done
	@echo "== per-kind images (-DSYN_KINDS_ENABLED: one kind, or all), at -Os and -O2"
	@for opt in -Os -O2; do for kind in all $(M4_KINDS); do \
	  if [ $$kind = all ]; then sel=""; else sel="-DSYN_KINDS_ENABLED=SYN_KIND_BIT($$kind)"; fi; \
	  $(ARM_EABI)gcc -std=c99 -ffp-contract=off -Iinclude -DSYN_REAL=float $(M4_CPU) $$opt \
	    -ffunction-sections -fdata-sections -DWITH_SYN $$sel --specs=nano.specs \
	    --specs=nosys.specs -Wl,--gc-sections bench/m4_image.c $(SRCS) -lm \
	    -o $(B)/m4/kind-$$kind$$opt.elf || exit 1; done; \
	  $(ARM_EABI)gcc -std=c99 -Iinclude $(M4_CPU) $$opt -ffunction-sections -fdata-sections \
	    --specs=nano.specs --specs=nosys.specs -Wl,--gc-sections bench/m4_image.c -lm \
	    -o $(B)/m4/kind-none$$opt.elf || exit 1; done
	@echo "== report (build/m4/report.json; tools/m4_report.py: sizes, syn_step's worst stack"
	@echo "   over its call graph, newlib's libm included; the per-kind table)"
	@python3 tools/m4_report.py $(B)/m4 $(ARM_EABI) $(M4_KINDS)

# 32-bit ARM Linux (armhf), float build: its golden-vector test and the unit tests under qemu-arm.
ARM_LINUX ?= arm-linux-gnueabihf-
RUNNER_ARGS ?=  # e.g. --csv FILE: the per-file results as CSV
qemu-arm:
	@mkdir -p $(B)/armhf
	$(ARM_LINUX)gcc $(ALLFLAGS) -DSYN_REAL=float -static $(SRCS) tests/runner.c -lm \
	  -o $(B)/armhf/runner
	@for t in $(UNITS); do \
	  $(ARM_LINUX)gcc $(ALLFLAGS) -DSYN_REAL=float -static $(SRCS) tests/$$t.c -lm \
	    $$(if [ $$t = heading ]; then echo "$(TRIG_WRAP)"; fi) -o $(B)/armhf/$$t || exit 1; done
	qemu-arm $(B)/armhf/runner $(RUNNER_ARGS) $(VECTORS)
	@for t in $(UNITS); do out=$$(qemu-arm $(B)/armhf/$$t) || { echo "$$out"; exit 1; }; \
	  echo "$$out" | tail -1; done

bench: $(B)/double/libsyntrack.a $(B)/float/libsyntrack.a
	$(CC) $(ALLFLAGS) bench/bench_step.c $(B)/double/libsyntrack.a -lm -o $(B)/double/bench
	$(CC) $(ALLFLAGS) -DSYN_REAL=float bench/bench_step.c $(B)/float/libsyntrack.a -lm \
	  -o $(B)/float/bench
	$(B)/double/bench $(B)/double/bench.json
	$(B)/float/bench $(B)/float/bench.json

clean:
	rm -rf $(B)

# The golden vectors in tests/vectors/, from the numba simulator (`syntrack export-vectors`):
# `make -C c vectors` regenerates them all (tests/c_library/test_c_vectors.py checks three).
SYNTRACK ?= ../.venv/bin/syntrack
EXPORT   := $(SYNTRACK) export-vectors --force --head 40 --pairs 20
# the integral kinds' files: fewer rows (they add pairs where anti-windup held the integrators)
EXPORT_SHORT := $(SYNTRACK) export-vectors --force --head 20 --pairs 10
vectors:
	$(EXPORT) paper-square --out tests/vectors/paper-square.txt
	$(EXPORT) paper-eight --out tests/vectors/paper-eight.txt
	$(EXPORT) mujoco-square --set plant=dynamic --set shaping.max_accel_m_s2=4 \
	  --set shaping.max_angular_accel_rad_s2=40 --out tests/vectors/shaped-saturated-square.txt
	$(EXPORT) paper-eight --set controller.kind=cascade-pi --set robot.max_wheel_torque_Nm=10 \
	  --out tests/vectors/pi-eight-saturated.txt
	$(EXPORT) paper-square --set controller.kind=cascade-computed-torque \
	  --out tests/vectors/computed-torque-square.txt
	$(EXPORT) paper-eight --set controller.kind=cascade-smc --out tests/vectors/smc-eight.txt
	$(EXPORT) paper-square --set controller.kind=cascade-synergetic-fd \
	  --out tests/vectors/finite-difference-square.txt
	$(EXPORT) paper-eight --set controller.kind=kinematic --set plant=kinematic \
	  --set disturbance.torque_noise.enabled=false --out tests/vectors/kinematic-eight.txt
	$(EXPORT_SHORT) paper-eight --set controller.kind=cascade-synergetic-integral \
	  --out tests/vectors/integral-eight.txt
	$(EXPORT_SHORT) paper-eight --set controller.kind=cascade-synergetic-integral \
	  --set robot.max_wheel_torque_Nm=10 --out tests/vectors/integral-eight-saturated.txt
	$(EXPORT_SHORT) paper-eight --set controller.kind=cascade-synergetic-bounded \
	  --set robot.max_wheel_torque_Nm=10 --out tests/vectors/bounded-eight-saturated.txt
	$(EXPORT_SHORT) paper-square --set controller.kind=cascade-synergetic-bounded \
	  --set controller.attractor=rational --set robot.max_wheel_torque_Nm=10 \
	  --out tests/vectors/bounded-rational-square.txt
	$(EXPORT_SHORT) paper-square --set robot.viscous_Nm_s_rad=0.1 --set robot.coulomb_Nm=1 \
	  --out tests/vectors/friction-square.txt
	$(EXPORT_SHORT) paper-eight --set controller.kind=cascade-pi --set robot.viscous_Nm_s_rad=0.1 \
	  --set robot.coulomb_Nm=1 --out tests/vectors/friction-pi-eight.txt

# include/syntrack_kinds.h, the per-kind tables (kind enum, gain structs, their statuses, checks
# and defaults), from the simulator's declaration: the controller registry and deploy/config.py
# (tests/c_library/test_c_tables.py fails while the checked-in file differs).
PYTHON ?= ../.venv/bin/python
tables:
	PYTHONPATH=../src $(PYTHON) -m syntrack.deploy.c_tables --write

# C++17 (include/syntrack.hpp, the header-only wrapper): `make -C c cpp-test` builds
# tests/cpp/test_wrapper.cpp (with the docs' example, tests/cpp/example.hpp) warning-free
# with -fno-exceptions -fno-rtti against each build of the library, g++ and clang++ (when
# present), and replays paper-eight's vectors through the wrapper and the C API side by side;
# prints "N passed, N failed". `bench` below also times syn_step through the wrapper.
.PHONY: cpp-test bench-cpp
CLANGXX     ?= clang++
CXXWARN     := -std=c++17 -Wall -Wextra -Wpedantic -Wconversion -Werror -fno-exceptions -fno-rtti
CXXSTRICT   := -Wsign-conversion -Wshadow -Wold-style-cast  # the test and the wrapper only
CXXFLAGS_ALL = $(CXXWARN) $(CFLAGS) -ffp-contract=off -Iinclude -Itests/cpp
CPP_VECTORS := tests/vectors/paper-eight.txt
CPP_HDRS    := include/syntrack.hpp tests/cpp/example.hpp $(HDRS)

# $(1): build folder (its libsyntrack.a), $(2): C++ compiler, $(3): extra flags
define cpp_rules
$(B)/$(1)/test_wrapper: tests/cpp/test_wrapper.cpp $(CPP_HDRS) $(B)/$(1)/libsyntrack.a
	$(2) $(CXXFLAGS_ALL) $(CXXSTRICT) $(3) tests/cpp/test_wrapper.cpp $(B)/$(1)/libsyntrack.a \
	  -lm -o $$@
$(B)/$(1)/bench_cpp: bench/bench_step.c include/syntrack.hpp $(HDRS) $(B)/$(1)/libsyntrack.a
	$(2) $(CXXFLAGS_ALL) $(3) -x c++ bench/bench_step.c -x none $(B)/$(1)/libsyntrack.a -lm \
	  -o $$@
endef
$(eval $(call cpp_rules,double,$(CXX),))
$(eval $(call cpp_rules,float,$(CXX),-DSYN_REAL=float))
$(eval $(call cpp_rules,clang-double,$(CLANGXX),))
$(eval $(call cpp_rules,clang-float,$(CLANGXX),-DSYN_REAL=float))

cpp-test: $(B)/double/test_wrapper $(B)/float/test_wrapper
	@set -e; builds="double float"; \
	if command -v $(CLANGXX) >/dev/null 2>&1; then \
	  $(MAKE) --no-print-directory $(B)/clang-double/test_wrapper \
	    $(B)/clang-float/test_wrapper >/dev/null; \
	  builds="$$builds clang-double clang-float"; \
	else echo "($(CLANGXX) not found: the clang++ builds are left out)"; fi; \
	p=0; f=0; for b in $$builds; do \
	  echo "== C++ $$b"; \
	  $(B)/$$b/test_wrapper $(CPP_VECTORS) > $(B)/$$b/cpp-test.log 2>&1 || true; \
	  grep -v '^PASS' $(B)/$$b/cpp-test.log || true; \
	  p=$$((p + $$(tail -1 $(B)/$$b/cpp-test.log | cut -d' ' -f1))); \
	  f=$$((f + $$(tail -1 $(B)/$$b/cpp-test.log | cut -d' ' -f3))); \
	done; echo "$$p passed, $$f failed"; test $$f -eq 0

# syn_step through the C++ wrapper (bench/bench_step.c compiled as C++), both builds.
bench-cpp: $(B)/double/bench_cpp $(B)/float/bench_cpp
	$(B)/double/bench_cpp $(B)/double/bench_cpp.json
	$(B)/float/bench_cpp $(B)/float/bench_cpp.json
