<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="GaitPlayback" guid="{6fe47c10-0ff4-5599-8817-e6b4cbee18e7}" description="A recorded gait trial (resources/trial.csv, or the CSV the record parameter names) played as the TransfemoralKnee inputs of the same names: thigh and shank angles, their rates and accelerations, hip accelerations, ground reaction force and its point" version="0.1.0" generationTool="build-fmu 0.1.0" license="MIT OR Apache-2.0" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="GaitPlayback" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="2"/>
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
  </UnitDefinitions>
  <LogCategories>
    <Category name="logStatusWarning" description="Calls that return fmi2Warning"/>
    <Category name="logStatusDiscard" description="Calls that return fmi2Discard (a result outside the model&apos;s domain)"/>
    <Category name="logStatusError" description="Calls that return fmi2Error (illegal call sequence, bad argument or value)"/>
    <Category name="logStatusFatal" description="Calls that return fmi2Fatal (an internal fault)"/>
    <Category name="logAll" description="Every FMI call, with its arguments"/>
  </LogCategories>
  <DefaultExperiment startTime="0.0" stopTime="1.5015" stepSize="0.0143" tolerance="1e-6"/>
  <ModelVariables>
    <ScalarVariable name="theta1" valueReference="0" description="Played from the record: Absolute thigh angle from the downward vertical, positive with the knee ahead of the hip" causality="output" variability="continuous">
      <Real unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <ScalarVariable name="theta2" valueReference="1" description="Played from the record: Absolute shank angle from the downward vertical, positive with the ankle ahead of the knee" causality="output" variability="continuous">
      <Real unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <ScalarVariable name="omega1" valueReference="2" description="Played from the record: Thigh angular velocity d(theta1)/dt" causality="output" variability="continuous">
      <Real unit="rad/s" displayUnit="deg/s"/>
    </ScalarVariable>
    <ScalarVariable name="omega2" valueReference="3" description="Played from the record: Shank angular velocity d(theta2)/dt" causality="output" variability="continuous">
      <Real unit="rad/s" displayUnit="deg/s"/>
    </ScalarVariable>
    <ScalarVariable name="alpha1" valueReference="4" description="Played from the record: Thigh angular acceleration d2(theta1)/dt2" causality="output" variability="continuous">
      <Real unit="rad/s2" displayUnit="deg/s2"/>
    </ScalarVariable>
    <ScalarVariable name="alpha2" valueReference="5" description="Played from the record: Shank angular acceleration d2(theta2)/dt2" causality="output" variability="continuous">
      <Real unit="rad/s2" displayUnit="deg/s2"/>
    </ScalarVariable>
    <ScalarVariable name="hip_ax" valueReference="6" description="Played from the record: Horizontal (forward) acceleration of the hip joint" causality="output" variability="continuous">
      <Real unit="m/s2"/>
    </ScalarVariable>
    <ScalarVariable name="hip_ay" valueReference="7" description="Played from the record: Vertical (upward) acceleration of the hip joint" causality="output" variability="continuous">
      <Real unit="m/s2"/>
    </ScalarVariable>
    <ScalarVariable name="F1" valueReference="8" description="Played from the record: Horizontal ground reaction force on the foot, positive forward" causality="output" variability="continuous">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="F2" valueReference="9" description="Played from the record: Vertical ground reaction force on the foot, positive upward" causality="output" variability="continuous">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="cop_dx" valueReference="10" description="Played from the record: Horizontal distance from the knee joint centre to where the ground reaction force acts (+ forward), used when grf_point = inputs" causality="output" variability="continuous">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="cop_dy" valueReference="11" description="Played from the record: Vertical distance from the knee joint centre to where the ground reaction force acts (+ up; negative below the knee), used when grf_point = inputs" causality="output" variability="continuous">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="interpolation" valueReference="12" description="How the outputs are made between the record&apos;s samples. Codes: 1 = hold: the last sample&apos;s value until the next sample (zero-order hold); 2 = linear: the straight line between the two samples around the time; 3 = cubic: a natural cubic spline through every sample" causality="parameter" variability="fixed" initial="exact">
      <Integer start="2" min="1" max="3"/>
    </ScalarVariable>
    <ScalarVariable name="record" valueReference="13" description="The record played: a CSV with a time column and any of the played signals&apos; columns (as knee inputs and knee analyze write it), by its path (absolute, or relative to the FMU&apos;s resources folder) or a file URI; read when set, played at its own times. The start, trial.csv, is the record embedded in the FMU" causality="parameter" variability="fixed" initial="exact">
      <String start="trial.csv"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="1" dependencies=""/>
      <Unknown index="2" dependencies=""/>
      <Unknown index="3" dependencies=""/>
      <Unknown index="4" dependencies=""/>
      <Unknown index="5" dependencies=""/>
      <Unknown index="6" dependencies=""/>
      <Unknown index="7" dependencies=""/>
      <Unknown index="8" dependencies=""/>
      <Unknown index="9" dependencies=""/>
      <Unknown index="10" dependencies=""/>
      <Unknown index="11" dependencies=""/>
      <Unknown index="12" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="1" dependencies=""/>
      <Unknown index="2" dependencies=""/>
      <Unknown index="3" dependencies=""/>
      <Unknown index="4" dependencies=""/>
      <Unknown index="5" dependencies=""/>
      <Unknown index="6" dependencies=""/>
      <Unknown index="7" dependencies=""/>
      <Unknown index="8" dependencies=""/>
      <Unknown index="9" dependencies=""/>
      <Unknown index="10" dependencies=""/>
      <Unknown index="11" dependencies=""/>
      <Unknown index="12" dependencies=""/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
