<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="GaitPlayback" instantiationToken="{6fe47c10-0ff4-5599-8817-e6b4cbee18e7}" description="A recorded gait trial (resources/trial.csv, or the CSV the record parameter names) played as the TransfemoralKnee inputs of the same names: thigh and shank angles, their rates and accelerations, hip accelerations, ground reaction force and its point" version="0.1.0" generationTool="build-fmu 0.1.0" license="MIT OR Apache-2.0" variableNamingConvention="flat">
  <CoSimulation modelIdentifier="GaitPlayback" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="false" canHandleVariableCommunicationStepSize="true" maxOutputDerivativeOrder="2" hasEventMode="false"/>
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
    <Unit name="N">
      <BaseUnit kg="1" m="1" s="-2"/>
    </Unit>
    <Unit name="m">
      <BaseUnit m="1"/>
    </Unit>
    <Unit name="s">
      <BaseUnit s="1"/>
    </Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logStatusWarning" description="Calls that return fmi3Warning"/>
    <Category name="logStatusDiscard" description="Calls that return fmi3Discard (a result outside the model&apos;s domain)"/>
    <Category name="logStatusError" description="Calls that return fmi3Error (illegal call sequence, bad argument or value)"/>
    <Category name="logStatusFatal" description="Calls that return fmi3Fatal (an internal fault)"/>
    <Category name="logAll" description="Every FMI call, with its arguments"/>
  </LogCategories>
  <DefaultExperiment startTime="0.0" stopTime="1.5015" stepSize="0.0143" tolerance="1e-6"/>
  <ModelVariables>
    <Float64 name="time" valueReference="1000000" description="Simulation time" causality="independent" variability="continuous" unit="s"/>
    <Float64 name="theta1" valueReference="0" description="Played from the record: Absolute thigh angle from the downward vertical, positive with the knee ahead of the hip" causality="output" variability="continuous" unit="rad" displayUnit="deg"/>
    <Float64 name="theta2" valueReference="1" description="Played from the record: Absolute shank angle from the downward vertical, positive with the ankle ahead of the knee" causality="output" variability="continuous" unit="rad" displayUnit="deg"/>
    <Float64 name="omega1" valueReference="2" description="Played from the record: Thigh angular velocity d(theta1)/dt" causality="output" variability="continuous" unit="rad/s" displayUnit="deg/s"/>
    <Float64 name="omega2" valueReference="3" description="Played from the record: Shank angular velocity d(theta2)/dt" causality="output" variability="continuous" unit="rad/s" displayUnit="deg/s"/>
    <Float64 name="alpha1" valueReference="4" description="Played from the record: Thigh angular acceleration d2(theta1)/dt2" causality="output" variability="continuous" unit="rad/s2" displayUnit="deg/s2"/>
    <Float64 name="alpha2" valueReference="5" description="Played from the record: Shank angular acceleration d2(theta2)/dt2" causality="output" variability="continuous" unit="rad/s2" displayUnit="deg/s2"/>
    <Float64 name="hip_ax" valueReference="6" description="Played from the record: Horizontal (forward) acceleration of the hip joint" causality="output" variability="continuous" unit="m/s2"/>
    <Float64 name="hip_ay" valueReference="7" description="Played from the record: Vertical (upward) acceleration of the hip joint" causality="output" variability="continuous" unit="m/s2"/>
    <Float64 name="F1" valueReference="8" description="Played from the record: Horizontal ground reaction force on the foot, positive forward" causality="output" variability="continuous" unit="N"/>
    <Float64 name="F2" valueReference="9" description="Played from the record: Vertical ground reaction force on the foot, positive upward" causality="output" variability="continuous" unit="N"/>
    <Float64 name="cop_dx" valueReference="10" description="Played from the record: Horizontal distance from the knee joint centre to where the ground reaction force acts (+ forward), used when grf_point = inputs" causality="output" variability="continuous" unit="m"/>
    <Float64 name="cop_dy" valueReference="11" description="Played from the record: Vertical distance from the knee joint centre to where the ground reaction force acts (+ up; negative below the knee), used when grf_point = inputs" causality="output" variability="continuous" unit="m"/>
    <Int32 name="interpolation" valueReference="12" description="How the outputs are made between the record&apos;s samples. Codes: 1 = hold: the last sample&apos;s value until the next sample (zero-order hold); 2 = linear: the straight line between the two samples around the time; 3 = cubic: a natural cubic spline through every sample" causality="parameter" variability="fixed" initial="exact" min="1" max="3" start="2"/>
    <String name="record" valueReference="13" description="The record played: a CSV with a time column and any of the played signals&apos; columns (as knee inputs and knee analyze write it), by its path (absolute, or relative to the FMU&apos;s resources folder) or a file URI; read when set, played at its own times. The start, trial.csv, is the record embedded in the FMU" causality="parameter" variability="fixed" initial="exact">
      <Start value="trial.csv"/>
    </String>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="0" dependencies=""/>
    <Output valueReference="1" dependencies=""/>
    <Output valueReference="2" dependencies=""/>
    <Output valueReference="3" dependencies=""/>
    <Output valueReference="4" dependencies=""/>
    <Output valueReference="5" dependencies=""/>
    <Output valueReference="6" dependencies=""/>
    <Output valueReference="7" dependencies=""/>
    <Output valueReference="8" dependencies=""/>
    <Output valueReference="9" dependencies=""/>
    <Output valueReference="10" dependencies=""/>
    <Output valueReference="11" dependencies=""/>
    <InitialUnknown valueReference="0" dependencies=""/>
    <InitialUnknown valueReference="1" dependencies=""/>
    <InitialUnknown valueReference="2" dependencies=""/>
    <InitialUnknown valueReference="3" dependencies=""/>
    <InitialUnknown valueReference="4" dependencies=""/>
    <InitialUnknown valueReference="5" dependencies=""/>
    <InitialUnknown valueReference="6" dependencies=""/>
    <InitialUnknown valueReference="7" dependencies=""/>
    <InitialUnknown valueReference="8" dependencies=""/>
    <InitialUnknown valueReference="9" dependencies=""/>
    <InitialUnknown valueReference="10" dependencies=""/>
    <InitialUnknown valueReference="11" dependencies=""/>
  </ModelStructure>
</fmiModelDescription>
