//! The thesis's display names of the task components.

use airgem_core::task::Component;

/// The thesis's symbol of a component, e.g. `κ_O`.
pub(crate) fn symbol(c: Component) -> &'static str {
    match c {
        Component::KappaO => "κ_O",
        Component::CO => "c_O",
        Component::KappaA => "κ_A",
        Component::CA => "c_A",
        Component::ThetaO0 => "θ_O0",
        Component::ThetaA0 => "θ_A0",
        Component::YP0 => "y_P0",
    }
}

/// What a component is, a few words.
pub(crate) fn description(c: Component) -> &'static str {
    match c {
        Component::KappaO => "shoulder stiffness",
        Component::CO => "shoulder damping",
        Component::KappaA => "elbow stiffness",
        Component::CA => "elbow damping",
        Component::ThetaO0 => "shoulder rest angle",
        Component::ThetaA0 => "elbow rest angle",
        Component::YP0 => "initial puck position",
    }
}
