<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="ExampleGain" guid="{6e37d005-d965-58d7-9034-25521c0e7167}" description="The template of an FMU over the project&apos;s FMI layer: y = k u" version="0.1.0" generationTool="build-fmu 0.1.0" license="MIT OR Apache-2.0" variableNamingConvention="flat" numberOfEventIndicators="0">
  <ModelExchange modelIdentifier="ExampleGain" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="true" completedIntegratorStepNotNeeded="true"/>
  <CoSimulation modelIdentifier="ExampleGain" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="true" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0"/>
  <UnitDefinitions>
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
  <DefaultExperiment startTime="0" stopTime="1.0" stepSize="0.01" tolerance="1e-6"/>
  <ModelVariables>
    <ScalarVariable name="u" valueReference="0" description="The input" causality="input" variability="continuous">
      <Real unit="1" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="k" valueReference="1" description="The gain" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" start="2.0"/>
    </ScalarVariable>
    <ScalarVariable name="y" valueReference="2" description="The output, k u" causality="output" variability="continuous">
      <Real unit="1"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="3" dependencies="1"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="3" dependencies="1 2"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
