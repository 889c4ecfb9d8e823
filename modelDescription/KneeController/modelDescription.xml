<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="KneeController" guid="{4b33eed4-1e79-5be8-9f8c-b7a0aa698218}" description="A controller of a powered prosthetic knee. Phase-based (the default): a gait phase measured from the thigh&apos;s angle and velocity (an IMU on the socket) and restarted at heel strike by the load, Winter&apos;s normal knee over that phase tracked by an impedance, sampled every sample_period. Finite-state (the hand-calibrated baseline): four gait phases, each an impedance (stiffness, damping, equilibrium flexion) on the knee angle and velocity, with transitions on the load, the knee&apos;s motion and the time in the phase" version="0.1.0" generationTool="build-fmu 0.1.0" license="MIT OR Apache-2.0" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="KneeController" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0"/>
  <UnitDefinitions>
    <Unit name="rad">
      <BaseUnit rad="1"/>
      <DisplayUnit name="deg" factor="57.29577951308232"/>
    </Unit>
    <Unit name="rad/s">
      <BaseUnit s="-1" rad="1"/>
      <DisplayUnit name="deg/s" factor="57.29577951308232"/>
    </Unit>
    <Unit name="N.m.s/rad">
      <BaseUnit kg="1" m="2" s="-1" rad="-1"/>
    </Unit>
    <Unit name="N">
      <BaseUnit kg="1" m="1" s="-2"/>
    </Unit>
    <Unit name="N.m">
      <BaseUnit kg="1" m="2" s="-2"/>
    </Unit>
    <Unit name="kg">
      <BaseUnit kg="1"/>
    </Unit>
    <Unit name="N.m/rad">
      <BaseUnit kg="1" m="2" s="-2" rad="-1"/>
    </Unit>
    <Unit name="s">
      <BaseUnit s="1"/>
    </Unit>
    <Unit name="1">
      <BaseUnit/>
    </Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logStatusWarning" description="Calls that return fmi2Warning"/>
    <Category name="logStatusDiscard" description="Calls that return fmi2Discard (a result outside the model&apos;s domain)"/>
    <Category name="logStatusError" description="Calls that return fmi2Error (illegal call sequence, bad argument or value)"/>
    <Category name="logStatusFatal" description="Calls that return fmi2Fatal (an internal fault)"/>
    <Category name="logAll" description="Every FMI call, with its arguments"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="1.0" stepSize="0.001" tolerance="1e-6"/>
  <ModelVariables>
    <ScalarVariable name="knee_angle" valueReference="0" description="Knee flexion, 0 at full extension, positive in flexion (the plant&apos;s knee_angle)" causality="input" variability="continuous">
      <Real unit="rad" displayUnit="deg" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="knee_velocity" valueReference="1" description="Knee flexion rate (the plant&apos;s knee_velocity)" causality="input" variability="continuous">
      <Real unit="rad/s" displayUnit="deg/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="load" valueReference="2" description="Vertical load on the foot, positive upward (the force plate&apos;s or the pylon&apos;s F2)" causality="input" variability="continuous">
      <Real unit="N" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="knee_torque" valueReference="3" description="The torque command on the shank, positive in extension (the plant&apos;s knee_torque): the phase&apos;s impedance, limited to +-torque_limit" causality="output" variability="continuous">
      <Real unit="N.m"/>
    </ScalarVariable>
    <ScalarVariable name="phase" valueReference="4" description="The controller&apos;s phase. Codes: 1 = early_stance: from heel strike until the stance flexion peaks (the knee extends again); 2 = late_stance: until toe-off (the load falls below swing_load, or the knee flexes past swing_flexion); 3 = early_swing: until the swing flexion peaks (the knee extends again); 4 = late_swing: until heel strike (the load rises above stance_load, or the knee, extended to heel_strike_flexion, flexes again)" causality="output" variability="discrete">
      <Integer min="1" max="4"/>
    </ScalarVariable>
    <ScalarVariable name="time_in_phase" valueReference="5" description="Time since the phase began" causality="output" variability="continuous">
      <Real unit="s"/>
    </ScalarVariable>
    <ScalarVariable name="stiffness_early_stance" valueReference="6" description="Stiffness of the phase&apos;s impedance: knee_torque = stiffness * (knee_angle - equilibrium) + damping * knee_velocity" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m/rad" min="0.0" max="2000.0" start="120.0"/>
    </ScalarVariable>
    <ScalarVariable name="damping_early_stance" valueReference="7" description="Damping of the phase&apos;s impedance" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m.s/rad" min="0.0" max="100.0" start="3.0"/>
    </ScalarVariable>
    <ScalarVariable name="equilibrium_early_stance" valueReference="8" description="Equilibrium knee flexion of the phase&apos;s impedance" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad" displayUnit="deg" min="-0.2" max="2.5" start="0.25"/>
    </ScalarVariable>
    <ScalarVariable name="stiffness_late_stance" valueReference="9" description="Stiffness of the phase&apos;s impedance: knee_torque = stiffness * (knee_angle - equilibrium) + damping * knee_velocity" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m/rad" min="0.0" max="2000.0" start="55.0"/>
    </ScalarVariable>
    <ScalarVariable name="damping_late_stance" valueReference="10" description="Damping of the phase&apos;s impedance" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m.s/rad" min="0.0" max="100.0" start="2.0"/>
    </ScalarVariable>
    <ScalarVariable name="equilibrium_late_stance" valueReference="11" description="Equilibrium knee flexion of the phase&apos;s impedance" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad" displayUnit="deg" min="-0.2" max="2.5" start="0.15"/>
    </ScalarVariable>
    <ScalarVariable name="stiffness_early_swing" valueReference="12" description="Stiffness of the phase&apos;s impedance: knee_torque = stiffness * (knee_angle - equilibrium) + damping * knee_velocity" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m/rad" min="0.0" max="2000.0" start="2.0"/>
    </ScalarVariable>
    <ScalarVariable name="damping_early_swing" valueReference="13" description="Damping of the phase&apos;s impedance" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m.s/rad" min="0.0" max="100.0" start="0.3"/>
    </ScalarVariable>
    <ScalarVariable name="equilibrium_early_swing" valueReference="14" description="Equilibrium knee flexion of the phase&apos;s impedance" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad" displayUnit="deg" min="-0.2" max="2.5" start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="stiffness_late_swing" valueReference="15" description="Stiffness of the phase&apos;s impedance: knee_torque = stiffness * (knee_angle - equilibrium) + damping * knee_velocity" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m/rad" min="0.0" max="2000.0" start="6.0"/>
    </ScalarVariable>
    <ScalarVariable name="damping_late_swing" valueReference="16" description="Damping of the phase&apos;s impedance" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m.s/rad" min="0.0" max="100.0" start="0.4"/>
    </ScalarVariable>
    <ScalarVariable name="equilibrium_late_swing" valueReference="17" description="Equilibrium knee flexion of the phase&apos;s impedance" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad" displayUnit="deg" min="-0.2" max="2.5" start="0.05"/>
    </ScalarVariable>
    <ScalarVariable name="min_phase_time" valueReference="18" description="The shortest time in a phase before a transition (a debounce)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="s" min="0.0" max="1.0" start="0.05"/>
    </ScalarVariable>
    <ScalarVariable name="swing_load" valueReference="19" description="Toe-off: late stance ends when the load falls below this (0, the default: no load cue, for a loop without a force signal; with one, about 5 % of body weight)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N" min="0.0" max="5000.0" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="stance_load" valueReference="20" description="Heel strike: late swing ends when the load rises above this (with a force signal, about 10 % of body weight)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N" min="0.0" max="5000.0" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="swing_flexion" valueReference="21" description="Toe-off without a load signal: late stance ends when the knee flexes past this" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad" displayUnit="deg" min="0.0" max="2.5" start="0.3"/>
    </ScalarVariable>
    <ScalarVariable name="heel_strike_flexion" valueReference="22" description="Heel strike without a load signal: late swing ends when the knee, extended to below this, flexes again" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad" displayUnit="deg" min="0.0" max="1.0" start="0.15"/>
    </ScalarVariable>
    <ScalarVariable name="torque_limit" valueReference="23" description="The actuator&apos;s torque limit" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m" min="0.0" max="1000.0" start="150.0"/>
    </ScalarVariable>
    <ScalarVariable name="initial_phase" valueReference="24" description="The phase the run starts in (a record that starts in swing starts in early or late swing). Codes: 1 = early_stance: from heel strike until the stance flexion peaks (the knee extends again); 2 = late_stance: until toe-off (the load falls below swing_load, or the knee flexes past swing_flexion); 3 = early_swing: until the swing flexion peaks (the knee extends again); 4 = late_swing: until heel strike (the load rises above stance_load, or the knee, extended to heel_strike_flexion, flexes again)" causality="parameter" variability="fixed" initial="exact">
      <Integer start="1" min="1" max="4"/>
    </ScalarVariable>
    <ScalarVariable name="thigh_angle" valueReference="25" description="Thigh angle from the vertical, positive in flexion (the plant&apos;s theta1; an IMU on the socket), for the phase-based mode" causality="input" variability="continuous">
      <Real unit="rad" displayUnit="deg" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="thigh_velocity" valueReference="26" description="Thigh angular velocity (the plant&apos;s omega1; the IMU&apos;s gyroscope), for the phase-based mode" causality="input" variability="continuous">
      <Real unit="rad/s" displayUnit="deg/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="mode" valueReference="27" description="How the controller follows the gait. Codes: 1 = phase_based: a continuous gait phase measured from the thigh (thigh_angle, thigh_velocity), Winter&apos;s normal knee over that phase tracked by an impedance (phase_stiffness, phase_damping), sampled every sample_period; 2 = finite_state: the hand-calibrated baseline: four phases switched on the knee&apos;s and the load&apos;s cues, each an impedance about its own equilibrium" causality="parameter" variability="fixed" initial="exact">
      <Integer start="1" min="1" max="2"/>
    </ScalarVariable>
    <ScalarVariable name="phase_stiffness" valueReference="28" description="Phase-based mode: stiffness of the impedance about the normal knee at the gait phase, knee_torque = phase_stiffness * (knee_angle - reference) + phase_damping * (knee_velocity - reference rate)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m/rad" min="0.0" max="5000.0" start="500.0"/>
    </ScalarVariable>
    <ScalarVariable name="phase_damping" valueReference="29" description="Phase-based mode: damping of the impedance about the normal knee" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m.s/rad" min="0.0" max="100.0" start="8.0"/>
    </ScalarVariable>
    <ScalarVariable name="sample_period" valueReference="30" description="Phase-based mode: the controller&apos;s sampling period; the torque is held between samples (a step longer than this samples once, at its start)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="s" min="1e-5" max="0.1" start="0.001"/>
    </ScalarVariable>
    <ScalarVariable name="gait_phase" valueReference="31" description="Phase-based mode: the gait phase measured from the thigh, 0 to 2*pi over a stride from heel strike (2*pi times the fraction of the stride)" causality="output" variability="continuous">
      <Real unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <ScalarVariable name="body_mass" valueReference="32" description="Phase-based mode: the wearer&apos;s body mass, which the load thresholds are fractions of the weight of" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg" min="1.0" max="500.0" start="75.0"/>
    </ScalarVariable>
    <ScalarVariable name="stance_load_fraction" valueReference="33" description="Phase-based mode: heel strike where the load rises above this fraction of body weight (the stride restarts there)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" min="0.0" max="2.0" start="0.1"/>
    </ScalarVariable>
    <ScalarVariable name="swing_load_fraction" valueReference="34" description="Phase-based mode: the foot unloaded where the load falls below this fraction of body weight" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" min="0.0" max="2.0" start="0.05"/>
    </ScalarVariable>
    <ScalarVariable name="reference_scale" valueReference="35" description="Phase-based mode: the reference knee is Winter&apos;s normal knee times this (1: as it is; a patient&apos;s fit from knee analyze --loop --tune)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" min="0.5" max="1.5" start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="reference_shift" valueReference="36" description="Phase-based mode: the reference knee is read this fraction of a stride later (0: as it is; a patient&apos;s fit)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" min="-0.2" max="0.2" start="0.0"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="4" dependencies="1 2"/>
      <Unknown index="5" dependencies=""/>
      <Unknown index="6" dependencies=""/>
      <Unknown index="32" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="4" dependencies="1 2 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 28 29 30 31 33 34 35 36 37"/>
      <Unknown index="5" dependencies=""/>
      <Unknown index="6" dependencies=""/>
      <Unknown index="32" dependencies=""/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
