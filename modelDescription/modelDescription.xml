<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="TransfemoralKnee" guid="{ff488674-5ed6-578c-862d-490ca154962c}" description="Knee and hip torques of a single-leg transfemoral prosthesis during walking (Kameni Nteutse &amp; Geletu 2024): planar thigh-shank inverse dynamics with Rayleigh friction and a ground reaction force at the foot" version="0.1.0" generationTool="build-fmu 0.1.0" license="MIT OR Apache-2.0" variableNamingConvention="flat" numberOfEventIndicators="0">
  <ModelExchange modelIdentifier="TransfemoralKnee" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="true" completedIntegratorStepNotNeeded="true"/>
  <CoSimulation modelIdentifier="TransfemoralKnee" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="true" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="true" maxOutputDerivativeOrder="0"/>
  <UnitDefinitions>
    <Unit name="rad">
      <BaseUnit rad="1"/>
      <DisplayUnit name="deg" factor="57.29577951308232"/>
    </Unit>
    <Unit name="rad/s">
      <BaseUnit s="-1" rad="1"/>
      <DisplayUnit name="deg/s" factor="57.29577951308232"/>
    </Unit>
    <Unit name="rad/s2">
      <BaseUnit s="-2" rad="1"/>
      <DisplayUnit name="deg/s2" factor="57.29577951308232"/>
    </Unit>
    <Unit name="m/s2">
      <BaseUnit m="1" s="-2"/>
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
    <Unit name="W">
      <BaseUnit kg="1" m="2" s="-3"/>
    </Unit>
    <Unit name="kg">
      <BaseUnit kg="1"/>
    </Unit>
    <Unit name="m">
      <BaseUnit m="1"/>
    </Unit>
    <Unit name="kg.m2">
      <BaseUnit kg="1" m="2"/>
    </Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logStatusWarning" description="Calls that return fmi2Warning"/>
    <Category name="logStatusDiscard" description="Calls that return fmi2Discard (a result outside the model&apos;s domain)"/>
    <Category name="logStatusError" description="Calls that return fmi2Error (illegal call sequence, bad argument or value)"/>
    <Category name="logStatusFatal" description="Calls that return fmi2Fatal (an internal fault)"/>
    <Category name="logAll" description="Every FMI call, with its arguments"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="1.5015" stepSize="0.0143" tolerance="1e-6"/>
  <ModelVariables>
    <ScalarVariable name="theta1" valueReference="0" description="Absolute thigh angle from the downward vertical, positive with the knee ahead of the hip" causality="input" variability="continuous">
      <Real unit="rad" displayUnit="deg" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="theta2" valueReference="1" description="Absolute shank angle from the downward vertical, positive with the ankle ahead of the knee" causality="input" variability="continuous">
      <Real unit="rad" displayUnit="deg" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="omega1" valueReference="2" description="Thigh angular velocity d(theta1)/dt" causality="input" variability="continuous">
      <Real unit="rad/s" displayUnit="deg/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="omega2" valueReference="3" description="Shank angular velocity d(theta2)/dt" causality="input" variability="continuous">
      <Real unit="rad/s" displayUnit="deg/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="alpha1" valueReference="4" description="Thigh angular acceleration d2(theta1)/dt2" causality="input" variability="continuous">
      <Real unit="rad/s2" displayUnit="deg/s2" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="alpha2" valueReference="5" description="Shank angular acceleration d2(theta2)/dt2" causality="input" variability="continuous">
      <Real unit="rad/s2" displayUnit="deg/s2" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="hip_ax" valueReference="6" description="Horizontal (forward) acceleration of the hip joint" causality="input" variability="continuous">
      <Real unit="m/s2" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="hip_ay" valueReference="7" description="Vertical (upward) acceleration of the hip joint" causality="input" variability="continuous">
      <Real unit="m/s2" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="beta2" valueReference="8" description="Knee friction coefficient beta2 (an input, so that a controller can vary the damping)" causality="input" variability="continuous">
      <Real unit="N.m.s/rad" min="0.0" start="0.3"/>
    </ScalarVariable>
    <ScalarVariable name="F1" valueReference="9" description="Horizontal ground reaction force on the foot, positive forward" causality="input" variability="continuous">
      <Real unit="N" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="F2" valueReference="10" description="Vertical ground reaction force on the foot, positive upward" causality="input" variability="continuous">
      <Real unit="N" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="m1" valueReference="11" description="Thigh mass" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg" min="0.01" max="100.0" start="8.0"/>
    </ScalarVariable>
    <ScalarVariable name="r1" valueReference="12" description="Distance from the hip to the thigh centre of mass" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" min="0.0" max="2.0" start="0.135962"/>
    </ScalarVariable>
    <ScalarVariable name="I1" valueReference="13" description="Thigh moment of inertia about its centre of mass" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg.m2" min="1e-6" max="10.0" start="0.082291376672"/>
    </ScalarVariable>
    <ScalarVariable name="L1" valueReference="14" description="Thigh length, hip to knee" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" min="0.01" max="2.0" start="0.314"/>
    </ScalarVariable>
    <ScalarVariable name="m2" valueReference="15" description="Shank and foot (prosthesis) mass" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg" min="0.01" max="100.0" start="3.46"/>
    </ScalarVariable>
    <ScalarVariable name="r2" valueReference="16" description="Distance from the knee to the shank centre of mass" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" min="0.0" max="2.0" start="0.2576"/>
    </ScalarVariable>
    <ScalarVariable name="I2" valueReference="17" description="Shank moment of inertia about its centre of mass" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg.m2" min="1e-6" max="10.0" start="0.108"/>
    </ScalarVariable>
    <ScalarVariable name="L2" valueReference="18" description="Shank length, knee to the paper&apos;s foot point where the ground reaction force acts (unused when grf_point = inputs)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" min="0.01" max="2.0" start="0.425"/>
    </ScalarVariable>
    <ScalarVariable name="g" valueReference="19" description="Gravitational acceleration" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m/s2" min="0.0" max="30.0" start="9.81"/>
    </ScalarVariable>
    <ScalarVariable name="beta1" valueReference="20" description="Hip friction coefficient beta1" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m.s/rad" min="0.0" max="1000.0" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="friction_model" valueReference="21" description="How beta2 enters the dissipation: paper (absolute shank velocity) or relative (knee velocity). Codes: 1 = paper: beta2*omega2: friction on the absolute shank velocity (the paper&apos;s form); 2 = relative: beta2*(omega2-omega1): a damper between thigh and shank on the knee velocity" causality="parameter" variability="fixed" initial="exact">
      <Integer start="1" min="1" max="2"/>
    </ScalarVariable>
    <ScalarVariable name="derivative_source" valueReference="22" description="Where omega and alpha come from: the inputs, input derivatives (FMI 2.0 Co-Simulation only) or differentiation (Co-Simulation only). Codes: 1 = inputs: the omega1, omega2, alpha1, alpha2 inputs; 2 = input_derivatives: FMI 2.0 Co-Simulation: first and second time derivatives of theta1, theta2 set as the FMU&apos;s input derivatives (FMI 3.0 has no call that sets them and refuses this code); 3 = differentiate: Co-Simulation: backward differences of theta1, theta2 over the last three communication points" causality="parameter" variability="fixed" initial="exact">
      <Integer start="1" min="1" max="3"/>
    </ScalarVariable>
    <ScalarVariable name="tau1" valueReference="23" description="Generalized torque conjugate to theta1 (the paper&apos;s tau1): hip joint torque minus knee joint torque" causality="output" variability="continuous">
      <Real unit="N.m"/>
    </ScalarVariable>
    <ScalarVariable name="tau2" valueReference="24" description="Knee joint torque exerted by the thigh side on the shank" causality="output" variability="continuous">
      <Real unit="N.m"/>
    </ScalarVariable>
    <ScalarVariable name="tau_hip" valueReference="25" description="Hip joint torque exerted by the pelvis on the thigh (tau1 + tau2)" causality="output" variability="continuous">
      <Real unit="N.m"/>
    </ScalarVariable>
    <ScalarVariable name="knee_angle" valueReference="26" description="Knee flexion angle theta1 - theta2 (0 at full extension, positive in flexion)" causality="output" variability="continuous">
      <Real unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <ScalarVariable name="knee_power" valueReference="27" description="Knee joint power tau2*(omega2 - omega1), positive when the knee actuator does positive work" causality="output" variability="continuous">
      <Real unit="W"/>
    </ScalarVariable>
    <ScalarVariable name="tau2_inertial" valueReference="28" description="Inertial part of tau2: (I2 + m2 r2^2) alpha2 + m2 L1 r2 cos(theta1 - theta2) alpha1" causality="output" variability="continuous">
      <Real unit="N.m"/>
    </ScalarVariable>
    <ScalarVariable name="tau2_centripetal" valueReference="29" description="Centripetal part of tau2: -m2 L1 r2 sin(theta1 - theta2) omega1^2" causality="output" variability="continuous">
      <Real unit="N.m"/>
    </ScalarVariable>
    <ScalarVariable name="tau2_hip_acceleration" valueReference="30" description="Hip-acceleration part of tau2: m2 r2 (hip_ax cos theta2 + hip_ay sin theta2)" causality="output" variability="continuous">
      <Real unit="N.m"/>
    </ScalarVariable>
    <ScalarVariable name="tau2_gravity" valueReference="31" description="Gravity part of tau2: m2 g r2 sin theta2" causality="output" variability="continuous">
      <Real unit="N.m"/>
    </ScalarVariable>
    <ScalarVariable name="tau2_friction" valueReference="32" description="Friction part of tau2: beta2 omega2 (paper) or beta2 (omega2 - omega1) (relative)" causality="output" variability="continuous">
      <Real unit="N.m"/>
    </ScalarVariable>
    <ScalarVariable name="tau2_grf" valueReference="33" description="Ground-reaction part of tau2: -L2 (F1 cos theta2 + F2 sin theta2) at the foot point, -(cop_dx F2 - cop_dy F1) at the given point" causality="output" variability="continuous">
      <Real unit="N.m"/>
    </ScalarVariable>
    <ScalarVariable name="cop_dx" valueReference="34" description="Horizontal distance from the knee joint centre to where the ground reaction force acts (+ forward), used when grf_point = inputs" causality="input" variability="continuous">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="cop_dy" valueReference="35" description="Vertical distance from the knee joint centre to where the ground reaction force acts (+ up; negative below the knee), used when grf_point = inputs" causality="input" variability="continuous">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="grf_point" valueReference="36" description="Where F1, F2 act: foot_point (the paper&apos;s, L2 along the shank) or inputs (the point cop_dx, cop_dy from the knee, e.g. the measured centre of pressure). Codes: 1 = foot_point: the paper&apos;s foot point, L2 from the knee along the shank axis; 2 = inputs: the point given by cop_dx, cop_dy (from the knee joint centre, lab axes), e.g. the measured centre of pressure" causality="parameter" variability="fixed" initial="exact">
      <Integer start="1" min="1" max="2"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="24" dependencies="1 2 3 4 5 6 7 8 9 10 11" dependenciesKind="dependent dependent dependent dependent fixed dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="25" dependencies="1 2 3 4 5 6 7 8 9 10 11 35 36" dependenciesKind="dependent dependent dependent dependent dependent fixed dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="26" dependencies="1 2 3 4 5 6 7 8 9 10 11 35 36" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="27" dependencies="1 2" dependenciesKind="constant constant"/>
      <Unknown index="28" dependencies="1 2 3 4 5 6 7 8 9 10 11 35 36" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="29" dependencies="1 2 5 6" dependenciesKind="dependent dependent dependent fixed"/>
      <Unknown index="30" dependencies="1 2 3" dependenciesKind="dependent dependent dependent"/>
      <Unknown index="31" dependencies="2 7 8" dependenciesKind="dependent dependent dependent"/>
      <Unknown index="32" dependencies="2" dependenciesKind="dependent"/>
      <Unknown index="33" dependencies="1 2 3 4 9" dependenciesKind="dependent dependent dependent dependent dependent"/>
      <Unknown index="34" dependencies="2 10 11 35 36" dependenciesKind="dependent dependent dependent dependent dependent"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="24" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 20 21 22 23" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="25" dependencies="1 2 3 4 5 6 7 8 9 10 11 15 16 17 18 19 20 22 23 35 36 37" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="26" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 35 36 37" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="27" dependencies="1 2" dependenciesKind="constant constant"/>
      <Unknown index="28" dependencies="1 2 3 4 5 6 7 8 9 10 11 15 16 17 18 19 20 22 23 35 36 37" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="29" dependencies="1 2 5 6 15 16 17 18 23" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="30" dependencies="1 2 3 15 16 17 23" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="31" dependencies="2 7 8 16 17" dependenciesKind="dependent dependent dependent dependent dependent"/>
      <Unknown index="32" dependencies="2 16 17 20" dependenciesKind="dependent dependent dependent dependent"/>
      <Unknown index="33" dependencies="1 2 3 4 9 22 23" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="34" dependencies="2 10 11 19 35 36 37" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
