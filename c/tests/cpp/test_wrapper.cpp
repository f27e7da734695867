// The C++ wrapper's test (syntrack.hpp), C++17 with -fno-exceptions -fno-rtti: a golden-vector
// file (c/tests/vectors/, as c/tests/runner.c reads it) replayed step by step through the
// wrapper and through the C API the way runner.c does, which must agree bit for bit (every
// output and the memory after each step); the wrapper's values against the file's: in double
// identical, in float within the runner's bound (FLOAT_TOL of each column's largest magnitude).
// Also: the documentation's example (example.hpp, shown in docs/deploy.md), a refused config
// (never steps), a controller with no config, reset and restore.
// Prints "N passed, N failed"; exits 1 when any failed.
//     test_wrapper VECTORS.txt
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "example.hpp"
#include "syntrack.hpp"

namespace {

constexpr double FLOAT_TOL = 2e-4;  // runner.c's bound for the float build
constexpr std::size_t N_REF = 7, N_MEAS = 5, N_MEM = 8, N_OUT = 11;
constexpr std::size_t MEM_BEFORE = 1 + N_REF + N_MEAS, OUT = MEM_BEFORE + N_MEM;
constexpr std::size_t N_COLS = OUT + N_OUT + N_MEM;
constexpr std::size_t SATURATED = 10;  // the output column of the saturation flags
constexpr bool SINGLE = SYN_SINGLE != 0;

int passed = 0, failed = 0;

void report(bool ok, const char *what, const char *detail = "")
{
    (ok ? passed : failed)++;
    std::printf("%s %s%s%s\n", ok ? "PASS" : "FAIL", what, detail[0] ? ": " : "", detail);
}

struct Field {
    const char *name;
    std::size_t offset;
    bool is_int;
};

#define SCALAR_(member, is_int) {#member, offsetof(syn_config_t, member), is_int},
#define GAIN_(group, member, is_int) {#group "." #member, offsetof(syn_config_t, group.member), \
                                      is_int != 0},
const Field FIELDS[] = {
    SCALAR_(kind, true) SCALAR_(dt_s, false) SCALAR_(k_x, false) SCALAR_(k_y, false)
    SCALAR_(k_theta, false) SCALAR_(derivative, true)
    SYN_GAIN_FIELDS(GAIN_)
    GAIN_(model, chassis_mass_kg, 0) GAIN_(model, com_offset_m, 0)
    GAIN_(model, wheel_radius_m, 0) GAIN_(model, half_track_m, 0)
    GAIN_(model, linear_inertia_kg, 0) GAIN_(model, angular_inertia_kgm2, 0)
    GAIN_(model, max_wheel_torque_Nm, 0) GAIN_(model, viscous_Nm_s_rad, 0)
    GAIN_(model, coulomb_Nm, 0)
    GAIN_(shaping, enabled, 1) GAIN_(shaping, max_speed_m_s, 0)
    GAIN_(shaping, max_turn_rate_rad_s, 0) GAIN_(shaping, max_accel_m_s2, 0)
    GAIN_(shaping, max_angular_accel_rad_s2, 0) GAIN_(shaping, bandwidth_rad_s, 0)
    GAIN_(shaping, max_lateral_accel_m_s2, 0)
    SCALAR_(max_wheel_torque_Nm, false)
};
#undef SCALAR_
#undef GAIN_

bool set_field(syn_config_t &config, const char *name, double value)
{
    for (const Field &f : FIELDS) {
        if (std::strcmp(f.name, name) == 0) {
            char *at = reinterpret_cast<char *>(&config) + f.offset;
            if (f.is_int) {
                const int v = static_cast<int>(value);
                std::memcpy(at, &v, sizeof v);
            } else {
                const syntrack::real v = static_cast<syntrack::real>(value);
                std::memcpy(at, &v, sizeof v);
            }
            return true;
        }
    }
    return false;
}

struct Vectors {
    syn_config_t config{};
    std::vector<std::array<double, N_COLS>> rows;
};

bool read_vectors(const char *path, Vectors &v)
{
    std::FILE *f = std::fopen(path, "r");
    if (!f) {
        std::printf("cannot open %s\n", path);
        return false;
    }
    char line[4096];
    bool ok = true;
    while (ok && std::fgets(line, sizeof line, f)) {
        char key[128], value[128];
        if (std::strncmp(line, "row ", 4) == 0) {
            std::array<double, N_COLS> row{};
            char *p = line + 4;
            for (double &x : row) {
                char *end;
                x = std::strtod(p, &end);
                ok = ok && end != p;
                p = end;
            }
            v.rows.push_back(row);
        } else if (std::strncmp(line, "config ", 7) == 0) {
            ok = std::sscanf(line + 7, "%127s %127s", key, value) == 2
                 && set_field(v.config, key, std::strtod(value, nullptr));
        }
    }
    std::fclose(f);
    if (!ok || v.rows.empty()) {
        std::printf("%s: malformed, or no rows\n", path);
    }
    return ok && !v.rows.empty();
}

void reference_of(const double *row, syn_reference_t &r, syn_measurement_t &s)
{
    auto at = [row](int j) { return static_cast<syntrack::real>(row[j]); };
    r = {at(1), at(2), at(3), at(4), at(5), at(6), at(7)};
    s = {at(8), at(9), at(10), at(11), at(12)};
}

// The file's memory (layout.py S_*) into a controller's, its other members kept (runner.c's
// memory_from).
syn_memory_t memory_of(const double *m, syn_memory_t memory)
{
    memory.prev_v_c_m_s = static_cast<syntrack::real>(m[0]);
    memory.prev_omega_c_rad_s = static_cast<syntrack::real>(m[1]);
    memory.has_prev = m[2] != 0.0;
    memory.int_v_Nm = static_cast<syntrack::real>(m[3]);
    memory.int_omega_Nm = static_cast<syntrack::real>(m[4]);
    memory.shaped_v_m_s = static_cast<syntrack::real>(m[5]);
    memory.shaped_omega_rad_s = static_cast<syntrack::real>(m[6]);
    memory.shaped_init = m[7] != 0.0;
    return memory;
}

std::array<double, N_OUT + N_MEM> values_of(const syn_output_t &o, const syn_memory_t &m)
{
    return {o.e_x_m, o.e_y_m, o.e_theta_rad, o.v_c_m_s, o.omega_c_rad_s, o.tau_right_cmd_Nm,
            o.tau_left_cmd_Nm, o.tau_right_Nm, o.tau_left_Nm, o.lyapunov,
            static_cast<double>(o.saturated), m.prev_v_c_m_s, m.prev_omega_c_rad_s,
            static_cast<double>(m.has_prev), m.int_v_Nm, m.int_omega_Nm, m.shaped_v_m_s,
            m.shaped_omega_rad_s, static_cast<double>(m.shaped_init)};
}

// The file through the wrapper (step, and the example's update) and the C API, side by side.
void replay(const Vectors &v, const char *name)
{
    syn_controller_t c_api;
    syntrack::Controller wrapped, example;
    bool same = true, created = syn_init(&c_api, &v.config) == SYN_OK;
    created = configure(wrapped, v.config) && configure(example, v.config) && created;
    std::array<double, N_OUT + N_MEM> scale{};
    for (const auto &row : v.rows) {
        for (std::size_t j = 0; j < N_OUT + N_MEM; j++) {
            scale[j] = std::fmax(scale[j], std::fabs(row[OUT + j]));
        }
    }
    int identical = 0, within = 0, flags_same = 0, values = 0;
    long long previous = -2;
    for (const auto &row : v.rows) {
        const long long k = static_cast<long long>(row[0]);
        syn_reference_t reference;
        syn_measurement_t measurement;
        reference_of(row.data(), reference, measurement);
        if (k != previous + 1) {  // a gap: every path starts from the file's memory
            c_api.memory = memory_of(row.data() + MEM_BEFORE, c_api.memory);
            wrapped.restore(c_api.memory);
            example.restore(c_api.memory);
        }
        previous = k;
        syn_output_t c_out;
        const syn_status_t c_status = syn_step(&c_api, &reference, &measurement, &c_out);
        const syntrack::Step step = wrapped.step(reference, measurement);
        const std::array<syntrack::real, 2> torques = update(example, reference, measurement);
        const auto got = values_of(step.output, wrapped.memory());
        const auto expected = values_of(c_out, c_api.memory);  // by value: no padding bytes
        const auto of_example = values_of(c_out, example.memory());
        same = same && step.status == c_status && c_status == SYN_OK
               && std::memcmp(got.data(), expected.data(), sizeof got) == 0
               && std::memcmp(of_example.data(), expected.data(), sizeof got) == 0
               && std::memcmp(step.torques_Nm.data(), torques.data(), sizeof torques) == 0
               && step.torques_Nm[0] == c_out.tau_right_Nm
               && step.torques_Nm[1] == c_out.tau_left_Nm;
        for (std::size_t j = 0; j < N_OUT + N_MEM; j++, values++) {
            const double golden = row[OUT + j];
            identical += got[j] == golden;
            if (j == SATURATED) {
                flags_same += got[j] == golden;
            } else {
                within += std::fabs(got[j] - golden) <= FLOAT_TOL * scale[j];
            }
        }
    }
    char what[256], detail[256];
    std::snprintf(what, sizeof what, "%s: the wrapper and the C API agree bit for bit", name);
    std::snprintf(detail, sizeof detail, "%zu steps, outputs, memory and torques",
                  v.rows.size());
    report(created && same, what, detail);
    std::snprintf(what, sizeof what, "%s: the wrapper's values against the file's (%s)", name,
                  SINGLE ? "float: within the runner's bound" : "double: identical");
    std::snprintf(detail, sizeof detail, "%d values, %d identical", values, identical);
    // float: every value but the saturation flags within the bound, the flags identical
    const int n_rows = static_cast<int>(v.rows.size());
    report(SINGLE ? within + n_rows == values && flags_same == n_rows : identical == values,
           what, detail);
}

void refused_config()
{
    syn_config_t config;
    syn_config_default(&config);
    config.dt_s = static_cast<syntrack::real>(NAN);
    syntrack::Controller controller = syntrack::Controller::create(config);
    const syn_reference_t reference{1, 2, 0, 1, 0, 0, 0};
    const syn_measurement_t measurement{0, 0, 0, 0, 0};
    const syntrack::Step step = controller.step(reference, measurement);
    bool ok = !controller.ok() && controller.status() == SYN_BAD_DT_S
              && std::strcmp(controller.status_name(), "dt_s") == 0
              && step.status == SYN_BAD_DT_S && !step.ok()
              && step.torques_Nm == std::array<syntrack::real, 2>{}
              && step.output.tau_right_Nm == 0 && step.output.tau_left_Nm == 0;
    report(ok, "a refused config: ok() false, its field named, step refused with zero torques");

    syntrack::Controller none;  // never created: refuses as syn_init refuses no config
    syn_controller_t c_api;
    const syn_status_t no_config = syn_init(&c_api, nullptr);
    const syntrack::Step none_step = none.step(reference, measurement);
    ok = !none.ok() && none.status() == no_config && no_config != SYN_OK
         && none_step.status == no_config && none_step.torques_Nm[0] == 0
         && none_step.torques_Nm[1] == 0;
    report(ok, "a controller with no config refuses to step", none.status_name());

    config.dt_s = static_cast<syntrack::real>(0.005);  // the same object, now accepted
    ok = configure(none, config) && none.step(reference, measurement).ok();
    report(ok, "configured later (the example's configure) it steps");
}

void reset_and_restore()
{
    syn_config_t config;
    syn_config_default(&config);
    config.kind = SYN_KIND_PI;  // a law with memory
    syntrack::Controller controller = syntrack::Controller::create(config);
    const syn_reference_t reference{1, 2, 0, 1, 0, 0, 0};
    const syn_measurement_t measurement{0, 0, 0, 0, 0};
    const syntrack::Step first = controller.step(reference, measurement);
    const syn_memory_t after_first = controller.memory();
    const syntrack::Controller snapshot = controller;  // a copy carries the memory
    const syntrack::Step second = controller.step(reference, measurement);
    controller.reset();
    const syntrack::Step again = controller.step(reference, measurement);
    controller.restore(after_first);
    syntrack::Controller copy = snapshot;
    const syntrack::Step restored = controller.step(reference, measurement);
    const syntrack::Step from_copy = copy.step(reference, measurement);
    const bool ok = first.ok() && after_first.int_v_Nm != 0
                    && first.torques_Nm != second.torques_Nm
                    && again.torques_Nm == first.torques_Nm
                    && restored.torques_Nm == second.torques_Nm
                    && from_copy.torques_Nm == second.torques_Nm;
    report(ok, "reset starts from rest; restore and a copy resume the memory");

    syn_measurement_t broken = measurement;  // syn_step refuses: zero torques, memory kept
    broken.v_m_s = static_cast<syntrack::real>(NAN);
    const syn_memory_t before = controller.memory();
    const syntrack::Step refused = controller.step(reference, broken);
    const bool kept = refused.status == SYN_BAD_INPUT && !refused.ok()
                      && refused.torques_Nm == std::array<syntrack::real, 2>{}
                      && controller.memory().int_v_Nm == before.int_v_Nm
                      && update(controller, reference, broken) == refused.torques_Nm;
    report(kept, "a non-finite measurement: the step refused with zero torques, memory kept",
           syntrack::status_name(refused.status));
}

}  // namespace

int main(int argc, char **argv)
{
    std::printf("syntrack C++ wrapper, %s build\n", SINGLE ? "float" : "double");
    refused_config();
    reset_and_restore();
    for (int i = 1; i < argc; i++) {
        Vectors v;
        const char *name = std::strrchr(argv[i], '/') ? std::strrchr(argv[i], '/') + 1 : argv[i];
        if (read_vectors(argv[i], v)) {
            replay(v, name);
        } else {
            report(false, name, "could not read the vectors");
        }
    }
    if (argc < 2) {
        report(false, "no vector file given");
    }
    std::printf("%d passed, %d failed\n", passed, failed);
    return failed ? 1 : 0;
}
