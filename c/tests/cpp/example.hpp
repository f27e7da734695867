#include "syntrack.hpp"

// Once, at configuration: syn_init through create(), no exceptions.
inline bool configure(syntrack::Controller &controller, const syn_config_t &config)
{
    controller = syntrack::Controller::create(config);
    return controller.ok();  // else controller.status_name(): "dt_s", "k_x", ...
}

// Every dt_s: the wheel torques {right, left} to apply, zero when the step is refused.
inline std::array<syntrack::real, 2> update(syntrack::Controller &controller,
                                            const syn_reference_t &reference,
                                            const syn_measurement_t &measurement)
{
    const syntrack::Step step = controller.step(reference, measurement);
    if (!step.ok()) {
        // syntrack::status_name(step.status): "a non-finite input", ...; count the fault
    }
    return step.torques_Nm;
}
